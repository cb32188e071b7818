"""A live session: capture, analysis and the per-frame step on one worker thread; no bpy here.

The Blender side only calls ``latest_result()`` once per timer tick and applies the DriveFrame it
gets, so the main thread never waits for the camera or the networks. The capture runs on its own
thread (``LatestFrameCapture``) that keeps only the newest frame, so a slow analysis drops frames
instead of building a backlog.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass

import numpy as np

from ..animation.pipeline import run_frames
from ..capture.frame import Frame
from ..capture.source import FrameSource
from ..capture.threaded import LatestFrameCapture
from ..errors import InvalidInputError

log = logging.getLogger(__name__)

#: a source that gives no frame for this long counts as lost
LOST_AFTER = 3.0


def failure_message(stage: str, exc: Exception) -> str:
    """What the user reads when the worker fails: the real cause, not always "the source"."""
    if isinstance(exc, ImportError):
        return (f"a package the extension needs could not be imported ({exc}): reinstall the extension "
                "for this Blender version")
    if stage == "models":
        return f"the expression models could not be loaded: {exc}"
    if stage == "analysis":
        return f"analyzing a frame failed: {type(exc).__name__}: {exc}"
    return str(exc)


@dataclass(frozen=True)
class StampedFrame(Frame):
    """A Frame with the clock time it came off the source (``time.perf_counter`` seconds)."""

    captured: float = 0.0


class StampedSource(FrameSource):
    """Wraps a source: stamps each frame with the clock time of its read and remembers a read error."""

    def __init__(self, source, clock=time.perf_counter):
        self.source = source
        self.clock = clock
        self.error: Exception | None = None
        self.frame_count = getattr(source, "frame_count", 0)

    def read(self) -> StampedFrame | None:
        try:
            frame = self.source.read()
        except Exception as exc:
            self.error = exc
            raise
        if frame is None:
            return None
        return StampedFrame(frame.rgb, frame.time, frame.index, frame.name, self.clock())

    def release(self) -> None:
        self.source.release()


@dataclass(frozen=True)
class LiveResult:
    """One processed frame. Times are ``time.perf_counter`` seconds.

    captured: the frame came off the source; started / finished: analysis on the worker; serial counts
    results (1, 2, ...) so the consumer can tell how many it skipped. Previews come separately (``latest_preview``).
    """

    serial: int
    frame_index: int
    frame_time: float
    captured: float
    started: float
    finished: float
    drive: object                 # DriveFrame
    analysis: object              # FrameAnalysis


class LiveSession:
    """Owns the source, a ``LatestFrameCapture``, the ``ExpressionAnalyzer`` and the ``AvatarDriver``.

    ``make_source`` and ``make_analyzer`` are called on the worker, so a slow camera open or model load
    never blocks the caller. ``state`` is "starting", "running", "ended" (the source ran out), "lost"
    (the source failed or gave no frame for ``lost_after`` s; ``error`` says why) or "stopped".
    ``preview_interval`` seconds between preview images (0 = none). ``error_stage`` says what failed:
    the "source", loading the "models" (or a package they need), or the "analysis" of a frame.
    """

    def __init__(self, make_source, make_analyzer, driver, preview_interval: float = 0.2,
                 lost_after: float = LOST_AFTER, clock=time.perf_counter):
        self._make_source, self._make_analyzer = make_source, make_analyzer
        self.driver = driver
        self.preview_interval = preview_interval
        self.lost_after = lost_after
        self.clock = clock
        self.state = "starting"
        self.error: str | None = None
        self.error_stage: str | None = None   # where it failed: "source", "models" or "analysis"
        self._stage = "source"
        self.frames = 0                  # results produced
        self.dropped = 0                 # source frames never analyzed (newest-only capture)
        self.analyzer = None
        self.capture: LatestFrameCapture | None = None
        self._stamped: StampedSource | None = None
        self._released = False
        self._result: LiveResult | None = None
        self._taken = 0
        self._preview: tuple[np.ndarray, tuple[int, int]] | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="emotional-avatar-live", daemon=True)

    # -- control (any thread) ---------------------------------------------------------------------
    def start(self) -> "LiveSession":
        self._thread.start()
        return self

    @property
    def alive(self) -> bool:
        """True while the worker thread runs."""
        return self._thread.is_alive()

    def stop(self, timeout: float = 3.0) -> None:
        """Stop the worker and the capture thread and release the source; safe to call twice.

        If the worker is inside a slow step (a camera open, a model load) when ``timeout`` ends, it keeps
        the source until that step returns, then sees the stop and releases it itself: the source is never
        released under a worker that may still read it, and the state stays "stopped".
        """
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)
        self._set_state("stopped")
        if self._thread.is_alive():
            log.warning("live worker did not stop within %.1f s; it releases the source when its step ends", timeout)
            return
        self._release()

    def _set_state(self, state: str) -> None:
        """Move to ``state``; "stopped" is final (the worker cannot overwrite it with "running")."""
        with self._lock:
            if self.state == "stopped":
                return
            if state != "stopped" or self.state in ("starting", "running"):
                self.state = state

    def _release(self) -> None:
        """Release the capture (or the bare source) once, whichever thread gets here first."""
        with self._lock:
            if self._released:
                return
            self._released = True
            capture, stamped = self.capture, self._stamped
        if capture is not None:
            capture.stop()
        elif stamped is not None:
            stamped.release()

    def latest_result(self) -> tuple[LiveResult | None, int]:
        """The newest result not handed out yet (or None) and how many newer-than-last results it replaces."""
        with self._lock:
            result = self._result
            if result is None or result.serial <= self._taken:
                return None, 0
            skipped = result.serial - self._taken - 1
            self._taken = result.serial
            return result, skipped

    def latest_preview(self) -> tuple[np.ndarray, tuple[int, int]] | None:
        """The newest preview not handed out yet: (flat float32 RGBA pixels, (width, height)), or None."""
        with self._lock:
            preview, self._preview = self._preview, None
            return preview

    # -- worker -------------------------------------------------------------------------------------
    def _run(self) -> None:
        self._stage = "source"
        try:
            self._start_up()
            if not self._stop.is_set():
                self._loop()
        except Exception as exc:        # the consumer reads state/error on the main thread and reports
            self.error = failure_message(self._stage, exc)
            self.error_stage = self._stage
            log.warning("live session failed (%s): %s", self._stage, self.error)
            if not self._stop.is_set():
                self._set_state("lost")
        finally:
            if self._stop.is_set():      # stop() may have timed out while a slow step ran: release here
                self._release()

    def _start_up(self) -> None:
        """Open the source, load the models, start the capture; each slow step is followed by a stop check."""
        stamped = StampedSource(self._make_source(), self.clock)
        with self._lock:
            self._stamped = stamped
        if self._stop.is_set():
            return
        self._stage = "models"
        self.analyzer = self._make_analyzer()
        if self._stop.is_set():
            return
        self._stage = "source"
        capture = LatestFrameCapture(stamped).start()
        with self._lock:
            self.capture = capture
        if not self._stop.is_set():
            self._set_state("running")

    def _loop(self) -> None:
        last_index = -1
        next_preview = 0.0
        for result in run_frames(_SessionReader(self), self.analyzer, self.driver, self._stop, clock=self.clock):
            frame, analysis = result.frame, result.analysis
            self.dropped += max(0, frame.index - last_index - 1)
            last_index = frame.index
            preview = None
            if self.preview_interval > 0 and result.started >= next_preview:
                next_preview = result.started + self.preview_interval
                preview = self._preview_of(frame, analysis)
            with self._lock:
                self.frames += 1
                self._result = LiveResult(self.frames, frame.index, frame.time, frame.captured, result.started,
                                          self.clock(), result.drive, analysis)
                if preview is not None:
                    self._preview = preview
        if not self._stop.is_set():
            self._set_state("ended")

    def _preview_of(self, frame, analysis) -> tuple[np.ndarray, tuple[int, int]]:
        """The captioned preview image of a frame, as Blender pixels and its size."""
        from .camera_preview import preview_rgb, to_blender_pixels

        caption = analysis.label or ("no face" if not analysis.face_found else "...")
        if analysis.face_found and analysis.low_confidence:
            caption += " (face hidden)"
        small = preview_rgb(frame.rgb, analysis.landmarks, caption)
        return to_blender_pixels(small), (small.shape[1], small.shape[0])


class _SessionReader(FrameSource):
    """The session's capture as the frame loop's source: waits for the newest frame, says when the source
    is lost (no frame for ``lost_after`` s), keeps the session's failure stage, and releases through it."""

    def __init__(self, session: LiveSession):
        self.session = session
        self.last_frame_at = session.clock()

    def read(self) -> StampedFrame | None:
        session = self.session
        session._stage = "source"
        while not session._stop.is_set():
            try:
                frame = session.capture.latest(timeout=0.1)
            except InvalidInputError:
                if session._stamped.error is not None:
                    raise
                if session.clock() - self.last_frame_at > session.lost_after:
                    raise InvalidInputError(f"no frame from the source for {session.lost_after:.0f} s") from None
                continue
            if frame is not None:
                self.last_frame_at = session.clock()
                session._stage = "analysis"    # the analysis and the step of this frame
            return frame
        return None

    def release(self) -> None:
        self.session._release()
