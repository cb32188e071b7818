"""The one frame loop (source -> analyzer -> driver) and the bake's analysis half, on the real smile video."""

import threading

import numpy as np
import pytest

from emotional_avatar.animation.bake import analyze_for_bake
from emotional_avatar.animation.defaults import DEFAULT_SETS_PATH, load_default_sets
from emotional_avatar.animation.displacements import read_document
from emotional_avatar.animation.driver import AvatarDriver, DriveSettings
from emotional_avatar.animation.pipeline import run_frames
from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.capture import Frame, FrameSource, VideoSource
from emotional_avatar.errors import AvatarError
from emotional_avatar.expression.analyzer import ExpressionAnalyzer
from testdata import shared

SMILE = ("video", "smile_neutral_640x360.mp4")
#: frames blacked out: no face there, so the bake must hold the live handles and the head's turn
HIDDEN = range(40, 46)


class HiddenFace(FrameSource):
    """The smile video with the HIDDEN frames black (the face gone for a moment); counts its releases."""

    def __init__(self):
        self.video = VideoSource(shared(*SMILE))
        self.frame_count = self.video.frame_count
        self.releases = 0

    def read(self):
        frame = self.video.read()
        if frame is not None and frame.index in HIDDEN:
            frame = Frame(np.zeros_like(frame.rgb), frame.time, frame.index)
        return frame

    def release(self):
        self.releases += 1
        self.video.release()


def _driver():
    head = load_default_avatar().head
    handles = np.array(read_document(DEFAULT_SETS_PATH)["provenance"]["handle_vertices"])
    _, details = load_default_sets()
    return AvatarDriver(head.vertices[handles], details, DriveSettings(mirror_mix=0.5))


def _frame_by_frame(source):
    """The bake's arrays written out plainly: each frame analyzed, the neutral adopted, stepped, held."""
    analyzer, driver = ExpressionAnalyzer(), _driver()
    values, live, quats, labels = [], [], [], []
    last_live, last_quat = np.zeros((len(driver.avatar_handles), 3), np.float32), np.array([1.0, 0, 0, 0])
    for frame in source:
        analysis = analyzer.analyze(frame.rgb, frame.time, frame.index)
        if not driver.has_neutral and analyzer.neutral is not None:
            driver.set_user_neutral(analyzer.neutral.landmarks)
        drive = driver.step(analysis)
        last_live = drive.live_handles if drive.live_handles is not None else last_live
        last_quat = drive.head_quaternion if drive.head_quaternion is not None else last_quat
        values.append(drive.values), live.append(last_live), quats.append(last_quat), labels.append(drive.label)
    return values, np.array(live), np.array(quats), labels


@pytest.fixture(scope="module")
def baked():
    source = HiddenFace()
    done = []
    report = analyze_for_bake(_driver(), source, ExpressionAnalyzer(), progress=lambda i, n: done.append((i, n)))
    return report, source, done


def test_bake_analysis_matches_the_frame_by_frame_path(baked):
    report, _, _ = baked
    values, live, quats, labels = _frame_by_frame(HiddenFace())
    assert report.frames == 72 and report.faces == 72 - len(HIDDEN)
    assert np.allclose(report.times, np.arange(72) / HiddenFace().video.fps)
    assert report.values == values and report.label_per_frame == labels
    assert np.array_equal(report.live, live) and np.array_equal(report.quats, quats)
    assert report.live.shape == (72, 100, 3) and report.quats.shape == (72, 4)
    assert sum(report.labels.values()) == 72 and report.labels.get(None, 0) >= len(HIDDEN)


def test_live_handles_and_head_turn_hold_through_the_lost_face(baked):
    report, _, _ = baked
    before = HIDDEN.start - 1
    for i in HIDDEN:
        assert np.array_equal(report.live[i], report.live[before])
        assert np.array_equal(report.quats[i], report.quats[before])
    assert np.abs(report.live[before]).max() > 0           # a real motion is held, not zeros


def test_bake_reports_progress_timings_and_releases_the_source(baked):
    report, source, done = baked
    assert done == [(i, 72) for i in range(1, 73)]
    assert source.releases >= 1
    assert set(report.stage_seconds) == {"analysis+step (overlapped)", "step"}
    assert 0 < report.stage_seconds["step"] < report.seconds and report.fps > 0
    assert np.array_equal(report.channel("EA happy"), [v["EA happy"] for v in report.values])


def test_a_cancelled_bake_raises_and_keeps_nothing():
    cancel = threading.Event()
    with pytest.raises(AvatarError, match="cancelled"):
        analyze_for_bake(_driver(), HiddenFace(), ExpressionAnalyzer(), cancel,
                         progress=lambda i, n: i == 5 and cancel.set())


def test_pipelined_and_in_thread_loops_give_the_same_frames():
    runs = [[(r.frame.index, r.drive.values, r.analysis.label)
             for r in run_frames(HiddenFace(), ExpressionAnalyzer(), _driver(), pipelined=pipelined)]
            for pipelined in (False, True)]
    assert runs[0] == runs[1] and len(runs[0]) == 72


def test_the_loop_without_a_driver_analyzes_only_and_a_cancel_stops_it():
    source, cancel = HiddenFace(), threading.Event()
    seen = []
    for result in run_frames(source, ExpressionAnalyzer(), cancel=cancel):
        assert result.drive is None and result.started <= result.finished
        seen.append(result.frame.index)
        if len(seen) == 3:
            cancel.set()
    assert seen == [0, 1, 2] and source.releases == 1


def test_an_abandoned_loop_releases_its_source():
    source = HiddenFace()
    results = run_frames(source, ExpressionAnalyzer())
    next(results)
    results.close()
    assert source.releases == 1
