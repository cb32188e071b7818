"""Live mode's core without Blender: the paced source, the worker session and the calibration wizard."""

import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from testdata import ROOT, shared

SMILE = ("video", "smile_neutral_640x360.mp4")


def _driver():
    from emotional_avatar.animation.driver import AvatarDriver
    from emotional_avatar.handles.layout import HANDLE_LANDMARKS

    rng = np.random.default_rng(0)
    return AvatarDriver(rng.normal(size=(len(HANDLE_LANDMARKS), 3)), {}, None)


def test_paced_source_plays_in_real_time_and_loops():
    from emotional_avatar.live.paced import PacedSource

    source = PacedSource(shared(*SMILE), fps=60, loop=True)
    t0 = time.perf_counter()
    frames = [source.read() for _ in range(90)]             # the video has 72 frames: it loops
    elapsed = time.perf_counter() - t0
    source.release()
    assert 89 / 60 - 0.02 <= elapsed < 89 / 60 + 1.0
    assert [f.index for f in frames] == list(range(90))
    assert frames[72].time == pytest.approx(72 / 60)
    assert np.array_equal(frames[72].rgb, frames[0].rgb)    # the loop restarted the video
    assert source.read() is None                            # released


def test_session_analyses_the_newest_frame_and_stops_cleanly():
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar.live.paced import PacedSource
    from emotional_avatar.live.session import LiveSession

    sources = []
    session = LiveSession(lambda: sources.append(PacedSource(shared(*SMILE))) or sources[-1],
                          ExpressionAnalyzer, _driver()).start()
    results, labels = [], []
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        state = session.state                               # read before taking: the last result may follow
        result, skipped = session.latest_result()
        if result is None and state not in ("starting", "running"):
            break
        if result is not None:
            results.append((result, skipped))
            labels.append((result.frame_index, result.drive.label))
        time.sleep(0.01)
    assert session.state == "ended" and session.error is None
    serials = [r.serial for r, _ in results]
    assert serials == sorted(set(serials))                  # each result handed out once, in order
    assert sum(s for _, s in results) + len(results) == session.frames
    assert all(r.captured <= r.started <= r.finished for r, _ in results)
    # by source frame (a loaded machine analyses fewer of them): neutral at the start, smiling from frame 20
    start = [label for index, label in labels if index < 10]
    smile = [label for index, label in labels if 40 <= index < 60]
    assert "neutral" in start and len(smile) >= 5 and smile.count("happy") >= 0.75 * len(smile)
    assert session.latest_preview() is not None
    session.stop()
    assert not session.alive and sources[0]._video is None
    assert not [t for t in threading.enumerate() if t.name.startswith("emotional-avatar")]


def test_session_reports_a_lost_source():
    from emotional_avatar.errors import InvalidInputError
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar.live.paced import PacedSource
    from emotional_avatar.live.session import LiveSession

    class Unplugged(PacedSource):
        def read(self):
            if self._count == 5:
                raise InvalidInputError("camera 0 stopped delivering frames")
            return super().read()

    session = LiveSession(lambda: Unplugged(shared(*SMILE)), ExpressionAnalyzer, _driver()).start()
    deadline = time.monotonic() + 20
    while session.state in ("starting", "running") and time.monotonic() < deadline:
        time.sleep(0.02)
    assert session.state == "lost" and "stopped delivering" in session.error
    session.stop()
    assert not session.alive


def test_session_that_cannot_open_its_source_is_lost_not_hung():
    from emotional_avatar.capture import open_source
    from emotional_avatar.live.session import LiveSession

    session = LiveSession(lambda: open_source("/no/such/video.mp4"), None, _driver()).start()
    session._thread.join(5)
    assert session.state == "lost" and "not found" in session.error


def test_a_missing_package_is_named_not_blamed_on_the_source():
    """The installed zip once lacked cloudpickle: the message must say so, not "the source was lost"."""
    from emotional_avatar.live.paced import PacedSource
    from emotional_avatar.live.session import LiveSession

    def analyzer_needing_a_missing_package():
        import cloudpickle_not_installed_anywhere  # noqa: F401

    session = LiveSession(lambda: PacedSource(shared(*SMILE)), analyzer_needing_a_missing_package, _driver()).start()
    session._thread.join(10)
    assert session.state == "lost" and session.error_stage == "models"
    assert "No module named 'cloudpickle_not_installed_anywhere'" in session.error
    assert "reinstall the extension" in session.error
    session.stop()
    assert not [t for t in threading.enumerate() if t.name.startswith("emotional-avatar")]


def test_a_session_stopped_while_its_models_load_stays_stopped():
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar.live.paced import PacedSource
    from emotional_avatar.live.session import LiveSession

    loading = threading.Event()

    def slow_analyzer():
        loading.set()
        time.sleep(4.0)                     # longer than stop()'s join: the worker outlives stop()
        return ExpressionAnalyzer()

    session = LiveSession(lambda: PacedSource(shared(*SMILE)), slow_analyzer, _driver()).start()
    assert loading.wait(10)
    session.stop(timeout=0.5)
    assert session.state == "stopped"
    session._thread.join(15)
    assert session.state == "stopped"        # the worker saw the stop and never said "running"
    assert not [t for t in threading.enumerate() if t.name.startswith("emotional-avatar")]


class _WatchedSource:
    """A real video source that records reads after its release (there must be none) and counts releases."""

    def __init__(self):
        from emotional_avatar.live.paced import PacedSource

        self.inner = PacedSource(shared(*SMILE))
        self.released = 0
        self.reads_after_release = 0

    def read(self):
        if self.released:
            self.reads_after_release += 1
        return self.inner.read()

    def release(self):
        self.released += 1
        self.inner.release()


@pytest.mark.parametrize("stage", ["source", "models", "capture", "analysis"])
def test_stopping_at_each_start_up_stage_stays_stopped_and_releases_once(stage):
    """Stop while each slow step runs, with stop()'s join shorter than the step: the worker outlives
    stop(), must not say "running" afterwards, must not read the released source, and releases it once."""
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar.live.session import LiveSession

    inside, source = threading.Event(), _WatchedSource()

    def slow(step, make):
        def run():
            if stage == step:
                inside.set()
                time.sleep(1.5)
            return make()
        return run

    class SlowAnalyzer(ExpressionAnalyzer):
        def analyze(self, *args, **kwargs):
            if stage == "analysis" and not inside.is_set():
                inside.set()
                time.sleep(1.5)
            return super().analyze(*args, **kwargs)

    session = LiveSession(slow("source", lambda: source), slow("models", SlowAnalyzer), _driver())
    if stage == "capture":                               # the capture thread's first read is slow
        original = source.read
        source.read = lambda: (inside.set(), time.sleep(1.5), original())[2] if not source.released else original()
    session.start()
    assert inside.wait(30)
    session.stop(timeout=0.2)
    assert session.state == "stopped"
    session._thread.join(15)
    time.sleep(0.3)
    assert session.state == "stopped" and not session.alive
    assert source.released == 1 and source.reads_after_release == 0, (source.released, source.reads_after_release)
    assert not [t for t in threading.enumerate() if t.name.startswith("emotional-avatar")]


def test_wizard_needs_neutral_and_enough_frames(tmp_path):
    from emotional_avatar.errors import InvalidInputError
    from emotional_avatar.live.wizard import CalibrationWizard

    with pytest.raises(InvalidInputError):
        CalibrationWizard(None, tmp_path / "x.json", labels=("happy", "sad"))
    with pytest.raises(InvalidInputError):
        CalibrationWizard(None, tmp_path / "x.json", frames_per_class=2)


def test_wizard_records_in_video_time_and_trains(tmp_path):
    from emotional_avatar.capture import open_source
    from emotional_avatar.expression.persist import load
    from emotional_avatar.live.wizard import CalibrationWizard

    # one take each: the smile video has one neutral stretch only (two takes in rounds: test below)
    wizard = CalibrationWizard(lambda: open_source(shared(*SMILE)), tmp_path / "me.json", ("neutral", "happy"),
                               frames_per_class=8, countdown=0.3, takes=1).start()
    wizard._thread.join(60)
    assert wizard.status.stage == "done", wizard.status.message
    assert wizard.status.counts == {"neutral": 8, "happy": 8}
    assert wizard.report.accuracy >= 0.9 and wizard.report.confusion.sum() == 16
    assert load(tmp_path / "me.json").classes_ == ("happy", "neutral")


def test_live_core_does_not_import_bpy():
    code = "import emotional_avatar.live.session, emotional_avatar.live.wizard, sys; assert 'bpy' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
