"""Choosing a frame source from what the user typed: a camera index, a video, an image or a folder."""

from __future__ import annotations

from pathlib import Path

from ..errors import InvalidInputError
from .images import IMAGE_SUFFIXES, ImageFolderSource
from .video import VideoSource


def open_source(spec):
    """A frame source for ``spec``: an int (or digit string) is a camera index; a folder or an image file
    gives an ImageFolderSource, and so does a list of images or folders; any other file a VideoSource."""
    if isinstance(spec, (list, tuple)):
        if len(spec) == 1:
            return open_source(spec[0])
        return ImageFolderSource(list(spec))      # several inputs: photos, each analyzed on its own
    if isinstance(spec, int) or (isinstance(spec, str) and spec.isdigit()):
        from .camera import CameraSource

        return CameraSource(int(spec))
    path = Path(spec)
    if path.is_dir() or path.suffix.lower() in IMAGE_SUFFIXES:
        return ImageFolderSource(path)
    if not path.exists():
        raise InvalidInputError(f"input not found: {path}")
    return VideoSource(path)
