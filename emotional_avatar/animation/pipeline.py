"""The frame loop: source -> analyzer -> driver, one result a frame (live session, bake, ``analyze``).

``run_frames`` is the one loop; callers keep only what differs (pacing, threads, where results go).
Pipelined, decoding and landmark inference (OpenCV releases the GIL in both) run on a worker
(``analyze_stream``) while the caller's thread (Blender's main thread when baking) does the per-frame
step, so the two overlap. The queue is bounded: a slow consumer pauses the worker instead of filling memory.
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass
from typing import Iterator

from ..errors import AvatarError

_DONE = object()


@dataclass(frozen=True)
class FrameResult:
    """One frame through the loop. Times are the loop's ``clock`` seconds (``time.perf_counter``).

    started: the loop took the frame up (before its analysis; pipelined, when the analysis came off the
    worker); finished: after the driver's step. ``drive`` is the DriveFrame, None without a driver.
    """

    frame: object                 # Frame
    analysis: object              # FrameAnalysis
    drive: object | None          # DriveFrame
    started: float
    finished: float


def run_frames(source, analyzer, driver=None, cancel: threading.Event | None = None, pipelined: bool = False,
               clock=time.perf_counter) -> Iterator[FrameResult]:
    """Yield a FrameResult for every frame of ``source`` until it ends or ``cancel`` is set.

    ``source`` has ``read() -> Frame | None`` and ``release()``; it is released when the loop ends, fails
    or is abandoned (close the generator). ``pipelined`` analyzes on a worker thread (``analyze_stream``)
    while this thread steps the driver; otherwise the caller's thread does both, and a cancel set during a
    frame's analysis skips its step. The driver takes the analyzer's neutral as the user's once it is known.
    """
    cancel = cancel or threading.Event()
    frames = analyze_stream(source, analyzer, cancel) if pipelined else _analyzed(source, analyzer, cancel, clock)
    try:
        for frame, analysis, *sync_start in frames:
            if cancel.is_set():
                return                                # queued or just analyzed: not stepped
            started = sync_start[0] if sync_start else clock()
            drive = None
            if driver is not None:
                adopt_neutral(driver, analyzer)
                drive = driver.step(analysis)
            yield FrameResult(frame, analysis, drive, started, clock())
    finally:
        frames.close()


def adopt_neutral(driver, analyzer) -> None:
    """The analyzer's neutral (once it has one) as the driver's user neutral, if the driver has none yet."""
    if not driver.has_neutral and getattr(analyzer, "neutral", None) is not None:
        driver.set_user_neutral(analyzer.neutral.landmarks)


def _analyzed(source, analyzer, cancel: threading.Event, clock) -> Iterator[tuple[object, object, float]]:
    """``(frame, analysis, started)`` on the caller's thread; the source is released at the end."""
    try:
        while not cancel.is_set():
            frame = source.read()
            if frame is None:
                return
            started = clock()
            yield frame, analyzer.analyze(frame.rgb, frame.time, frame.index), started
    finally:
        source.release()


def analyze_stream(source, analyzer, cancel: threading.Event | None = None,
                   queue_size: int = 16) -> Iterator[tuple[object, object]]:
    """Yield ``(frame, analysis)`` for every frame of ``source`` (a capture source with ``read()``).

    The source is released when the stream ends, fails or is abandoned. An exception on the
    worker is re-raised here; ``cancel.set()`` stops the worker after the current frame. The
    caller's ``cancel`` is only read, never set: after a normal end it still says "not cancelled".
    """
    cancel = cancel or threading.Event()
    stop = threading.Event()                  # ours: set when the consumer is done or abandons the stream
    halted = lambda: stop.is_set() or cancel.is_set()  # noqa: E731
    results: queue.Queue = queue.Queue(maxsize=queue_size)
    failure: list[BaseException] = []

    def work():
        try:
            while not halted():
                frame = source.read()
                if frame is None:
                    break
                item = (frame, analyzer.analyze(frame.rgb, frame.time, frame.index))
                while not halted():
                    try:
                        results.put(item, timeout=0.1)
                        break
                    except queue.Full:
                        continue
        except BaseException as exc:  # noqa: BLE001 - handed to the consumer
            failure.append(exc)
        finally:
            source.release()
            _put_final(results)

    worker = threading.Thread(target=work, name="emotional-avatar-analysis", daemon=True)
    worker.start()
    try:
        while True:
            item = results.get()
            if item is _DONE:
                break
            yield item
        if failure:
            exc = failure[0]
            raise exc if isinstance(exc, AvatarError) else AvatarError(f"video analysis failed: {exc}") from exc
    finally:
        stop.set()
        worker.join(timeout=5)


def _put_final(results: queue.Queue) -> None:
    """Post the end marker even if the consumer stopped reading (drop the oldest item to make room)."""
    while True:
        try:
            results.put_nowait(_DONE)
            return
        except queue.Full:
            try:
                results.get_nowait()
            except queue.Empty:
                pass
