"""A single image, a folder of images or a list of image files as a frame source.

The photos are *stills*: each one is a separate picture, typically of a different moment or person, so
consumers (``analyze``, calibration) detect the face afresh in each and carry nothing from one photo
to the next (no tracking, no temporal filter, no smoothing); ``ImageFolderSource.stills`` says so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from .frame import Frame
from .source import FrameSource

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


def image_files(spec) -> list[Path]:
    """The image files of ``spec``: one image, a folder (its images in name order) or a list of either."""
    if isinstance(spec, (list, tuple)):
        if not spec:
            raise InvalidInputError("no images given")
        return [f for item in spec for f in image_files(item)]
    path = Path(spec)
    if path.is_file():
        if path.suffix.lower() not in IMAGE_SUFFIXES:
            raise InvalidInputError(f"{path} is not an image ({', '.join(IMAGE_SUFFIXES)}): give videos one at a time")
        return [path]
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise InvalidInputError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in folder {path}")
        return files
    raise InvalidInputError(f"image or folder not found: {path}")


class ImageFolderSource(FrameSource):
    """The images of a folder in name order, one image file, or a list of them; time advances by 1/fps per image.

    ``stills`` is True: every image is analyzed on its own (see the module docstring).
    """

    stills = True

    def __init__(self, path, fps: float = 30.0):
        self.files = image_files(path)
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
    def release(self) -> None:
        """Stop: later reads return None."""
        self._next = len(self.files)
