"""A capture thread that always holds only the newest frame of a live source."""

from __future__ import annotations

import logging
import threading

from ..errors import InvalidInputError
from .frame import Frame
from .source import FrameSource

log = logging.getLogger(__name__)


class LatestFrameCapture(FrameSource):
    """Reads ``source`` on its own thread; ``latest()`` returns the newest frame and drops older ones.

    A slow consumer therefore never falls behind (no growing queue), and the source is released when
    ``stop()`` is called, when it ends, or when it fails (the error is re-raised by ``latest()``).
    ``source`` needs ``read() -> Frame | None`` and ``release()``. The capture is itself a source once
    started: ``read()`` is ``latest(read_timeout)`` and ``release()`` is ``stop()``.
    """

    def __init__(self, source, read_timeout: float = 2.0):
        self.source = source
        self.read_timeout = read_timeout
        self._frame: Frame | None = None
        self._error: Exception | None = None
        self._ended = False
        self._taken = -1                       # index of the last frame handed over
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="emotional-avatar-capture", daemon=True)

    def start(self) -> "LatestFrameCapture":
        """Start reading on the capture thread; returns self."""
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                frame = self.source.read()
                with self._cond:
                    if frame is None:
                        self._ended = True
                    else:
                        self._frame = frame    # overwrite: only the newest frame is kept
                    self._cond.notify_all()
                if frame is None:
                    break
        except Exception as exc:               # handed to the consumer thread, which re-raises it
            with self._cond:
                self._error = exc
                self._cond.notify_all()
        finally:
            self.source.release()

    def latest(self, timeout: float = 2.0) -> Frame | None:
        """The newest frame not handed over yet, waiting up to ``timeout`` s; None when the source ended.

        Raises the source's error if it failed, and InvalidInputError if no frame came in time.
        """
        with self._cond:
            ready = self._cond.wait_for(
                lambda: self._error or self._ended or (self._frame is not None and self._frame.index > self._taken),
                timeout)
            if self._error is not None:
                raise self._error
            if self._frame is not None and self._frame.index > self._taken:
                self._taken = self._frame.index
                return self._frame
            if self._ended:
                return None
            if not ready:
                raise InvalidInputError(f"no frame from the source within {timeout:.1f} s")
            return None

    def read(self) -> Frame | None:
        """``latest(read_timeout)``: the newest frame, None when the source ended."""
        return self.latest(self.read_timeout)

    def release(self) -> None:
        """``stop()``: the capture thread ends and releases the source."""
        self.stop()

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the thread and release the source.

        The thread releases the source itself on its way out; it is only released from here when the
        thread never started, because releasing an OpenCV capture in the middle of a read can crash.
        """
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)
            if self._thread.is_alive():
                log.warning("capture thread did not stop within %.1f s; it releases the source when its read returns",
                            timeout)
        elif self._thread.ident is None:
            self.source.release()

    def __enter__(self):
        return self.start()
