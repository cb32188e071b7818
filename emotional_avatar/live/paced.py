"""A video file played at its own frame rate (or a given one), like a webcam: frames are not read ahead."""

from __future__ import annotations

import time

from ..capture.frame import Frame
from ..capture.source import FrameSource
from ..capture.video import VideoSource


class PacedSource(FrameSource):
    """Frames of ``path`` released no faster than ``fps``; ``loop`` restarts the video at its end.

    Frame times and indices keep counting across loops, as a camera's would. ``duration`` (seconds of
    wall-clock) ends the source early; None plays until the video (or the last loop) ends.
    """

    def __init__(self, path, fps: float | None = None, loop: bool = False, duration: float | None = None,
                 clock=time.perf_counter, sleep=time.sleep):
        self.path = path
        self._video = VideoSource(path)
        self.fps = float(fps or self._video.fps)
        self.frame_count = self._video.frame_count
        self.loop = loop
        self.duration = duration
        self._clock, self._sleep = clock, sleep
        self._start: float | None = None
        self._count = 0

    def read(self) -> Frame | None:
        """The next frame, waiting until its time has come; None at the end."""
        if self._video is None:
            return None
        if self._start is None:
            self._start = self._clock()
        due = self._start + self._count / self.fps
        if self.duration is not None and due - self._start >= self.duration:
            self.release()
            return None
        frame = self._video.read()
        if frame is None and self.loop:
            self._video = VideoSource(self.path)
            frame = self._video.read()
        if frame is None:
            self.release()
            return None
        wait = due - self._clock()
        if wait > 0:
            self._sleep(wait)
        out = Frame(frame.rgb, self._count / self.fps, self._count, frame.name)
        self._count += 1
        return out

    def release(self) -> None:
        """Close the video; safe to call twice."""
        if self._video is not None:
            self._video.release()
            self._video = None
