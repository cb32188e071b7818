"""A single image or a folder of images as a frame source."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from .frame import Frame

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


def read_rgb(path) -> np.ndarray:
    """An image file as RGB uint8 (h, w, 3); grey images are expanded to three channels."""
    import cv2

    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"image not found: {path}")
    data = np.fromfile(str(path), dtype=np.uint8)     # fromfile + imdecode also copes with non-ASCII paths
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if bgr is None:
        raise InvalidInputError(f"cannot read image {path} (not an image, or corrupt)")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


class ImageFolderSource:
    """The images of a folder in name order (or one image file); time advances by 1/fps per image."""

    def __init__(self, path, fps: float = 30.0):
        path = Path(path)
        if path.is_file():
            self.files = [path]
        elif path.is_dir():
            self.files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
            if not self.files:
                raise InvalidInputError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in folder {path}")
        else:
            raise InvalidInputError(f"image or folder not found: {path}")
        self.fps = fps
        self._next = 0

    def read(self) -> Frame | None:
        """Next image, or None after the last one."""
        if self._next >= len(self.files):
            return None
        path = self.files[self._next]
        frame = Frame(read_rgb(path), self._next / self.fps, self._next, path.name)
        self._next += 1
        return frame

    def __iter__(self):
        while (frame := self.read()) is not None:
            yield frame

    def release(self) -> None:
        """Stop: later reads return None."""
        self._next = len(self.files)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
