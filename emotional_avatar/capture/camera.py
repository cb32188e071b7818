"""Webcam by index, opened with the platform's preferred OpenCV backend and falling back to CAP_ANY."""

from __future__ import annotations

import logging
import sys
import time

from ..errors import InvalidInputError
from .frame import Frame
from .source import FrameSource

log = logging.getLogger(__name__)


def backend_order(platform: str | None = None) -> list[str]:
    """OpenCV backend names to try, best first, for ``platform`` (``sys.platform`` by default).

    V4L2 on Linux and AVFoundation on macOS are the native APIs; on Windows MSMF opens most cameras
    but is slow to start on some, so DirectShow is the next try. CAP_ANY (OpenCV's own choice) is last.
    """
    platform = platform or sys.platform
    if platform.startswith("linux"):
        names = ["CAP_V4L2"]
    elif platform == "darwin":
        names = ["CAP_AVFOUNDATION"]
    elif platform.startswith("win"):
        names = ["CAP_MSMF", "CAP_DSHOW"]
    else:
        names = []
    return names + ["CAP_ANY"]


class CameraSource(FrameSource):
    """A webcam. ``read()`` returns the next Frame; ``release()`` frees the device (also on errors).

    Raises InvalidInputError when no backend can open the camera or it gives no first frame.
    """

    def __init__(self, index: int = 0, width: int | None = None, height: int | None = None,
                 backend: str | None = None):
        import cv2

        self.index = index
        self.capture = None
        self.backend = None
        order = backend_order() if backend in (None, "", "AUTO") else list(dict.fromkeys([backend, "CAP_ANY"]))
        for name in order:
            capture = cv2.VideoCapture(index, getattr(cv2, name))
            if capture.isOpened():
                self.capture, self.backend = capture, name
                break
            capture.release()
        if self.capture is None:
            raise InvalidInputError(f"camera {index} could not be opened (tried {', '.join(order)}); "
                                    "check it is connected and that this program may use the camera")
        if width and height:
            self.capture.set(cv2.CAP_PROP_FRAME_WIDTH, width)
            self.capture.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
        self._start = time.monotonic()
        self._count = 0
        log.info("camera %d opened with %s", index, self.backend)

    def read(self) -> Frame:
        """Next frame; on a failed read the device is released and InvalidInputError raised."""
        import cv2

        if self.capture is None:
            raise InvalidInputError(f"camera {self.index} is closed")
        ok, bgr = self.capture.read()
        if not ok or bgr is None:
            self.release()
            raise InvalidInputError(f"camera {self.index} stopped delivering frames")
        frame = Frame(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), time.monotonic() - self._start, self._count)
        self._count += 1
        return frame

    def release(self) -> None:
        """Free the device; safe to call twice."""
        if self.capture is not None:
            self.capture.release()
            self.capture = None
