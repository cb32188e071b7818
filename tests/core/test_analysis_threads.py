"""The per-frame analysis keeps to its own thread: no numpy BLAS workers left spinning beside it.

Live mode analyses on a worker thread, on machines with as few as two cores; OpenBLAS threads that spin
after a call (the OpenBLAS in Blender 4.5's numpy starts them even for a 2x2 inverse) take the other core.
"""

from __future__ import annotations

import time

import pytest

resource = pytest.importorskip("resource")      # process CPU time of all threads (POSIX)

from testdata import shared
from trackdata import SMILE, tracker


def _process_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _calibration():
    """A pose-compensated calibration on the man's own frames (neutral 0-16, happy 20-67)."""
    from emotional_avatar.expression.calibration import calibrate
    from trackdata import landmarks

    marks = landmarks(SMILE)
    return calibrate({"neutral": marks[0:17], "happy": marks[20:68]})[0]


@pytest.mark.parametrize("calibrated", [False, True], ids=["uncalibrated", "calibrated"])
def test_the_per_frame_analysis_uses_no_other_thread(calibrated):
    from threadpoolctl import threadpool_info

    from emotional_avatar.capture import VideoSource
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    if max((p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"), default=1) < 2:
        pytest.skip("BLAS runs one thread here: nothing could spin")
    frames = [f.rgb for _, f in zip(range(40), VideoSource(shared("video", SMILE)))]
    analyzer = ExpressionAnalyzer(tracker=tracker(), classifier=_calibration() if calibrated else None)
    tracker().reset()
    for frame in frames[:5]:              # detection, then tracking; BLAS threads woken here have time to sleep
        analyzer.analyze(frame)
    time.sleep(0.5)
    process, own = _process_cpu(), time.thread_time()
    for frame in frames[5:]:
        analyzer.analyze(frame)
    process, own = _process_cpu() - process, time.thread_time() - own
    tracker().reset()
    # spinning workers would add about as much CPU time as the analysis itself
    assert process - own < 0.2 * own, f"other threads used {process - own:.3f} s beside {own:.3f} s"
