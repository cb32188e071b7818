"""A video file as a frame source."""

from __future__ import annotations

import logging
from pathlib import Path

from ..errors import InvalidInputError
from .frame import Frame
from .source import FrameSource

log = logging.getLogger(__name__)


class VideoSource(FrameSource):
    """Frames of a video file in order. Iterate it, or call ``read()`` until it returns None.

    A missing, unreadable or truncated file raises InvalidInputError when opened (the first frame
    is decoded up front, so a broken file fails here rather than later).
    """

    def __init__(self, path):
        import cv2

        self.path = Path(path)
        if not self.path.is_file():
            raise InvalidInputError(f"video not found: {self.path}")
        self.capture = cv2.VideoCapture(str(self.path), cv2.CAP_FFMPEG)
        if not self.capture.isOpened():
            self.capture.release()
            raise InvalidInputError(f"cannot open video {self.path} (not a video, or truncated/corrupt)")
        self.fps = float(self.capture.get(cv2.CAP_PROP_FPS)) or 30.0
        self.frame_count = int(self.capture.get(cv2.CAP_PROP_FRAME_COUNT))
        self._count = 0
        self._pending = self._decode()
        if self._pending is None:
            raise InvalidInputError(f"video {self.path} has no readable frame (truncated/corrupt?)")

    def _decode(self) -> Frame | None:
        import cv2

        if self.capture is None:
            return None
        ok, bgr = self.capture.read()
        if not ok or bgr is None:
            if 0 < self._count < self.frame_count:
                log.warning("video %s ended at frame %d of %d", self.path.name, self._count, self.frame_count)
            self.release()
            return None
        # time from the frame index and the nominal rate: container timestamps are unreliable across backends
        frame = Frame(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), self._count / self.fps, self._count)
        self._count += 1
        return frame

    def read(self) -> Frame | None:
        """Next frame, or None at the end (the file is then closed)."""
        frame, self._pending = self._pending, None
        if frame is None:
            return self._decode()
        return frame
    def release(self) -> None:
        """Close the file; safe to call twice."""
        if self.capture is not None:
            self.capture.release()
            self.capture = None
