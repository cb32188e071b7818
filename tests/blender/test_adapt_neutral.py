""""Adapt Neutral" (issue 19, part 4) in live mode and bake, under the bpy module, on the man's real video.

The calibration is the man's own (neutral 0-16, happy 20-67), its neutral then moved as if recorded another
day (the inner brows 1.5% of the eye span lower, as tests/core/test_recognition_neutral.py does). With the
setting on, the frames the calibration calls neutral move the running neutral back toward the man's real
one and the Live panel counts them; with it off, or without a calibration, nothing adapts.
"""

import time

import numpy as np
import bpy
import pytest

from panelkit import TIMER, RecordingLayout, draw, make_avatar
from testdata import shared

SMILE = "video/smile_neutral_640x360.mp4"       # 72 frames: neutral 0-16, happy 20-67, neutral 70-71
SHIFT = 0.015                                   # eye spans, inner brows lowered


def _track(path):
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.landmarks import FaceTracker

    tracker = FaceTracker()
    return np.array([tracker.update(frame.rgb).landmarks for frame in VideoSource(path)])


@pytest.fixture(scope="module")
def calibration(ext, tmp_path_factory):
    """(the man's true neutral, the shifted one, the path of the calibration saved with the shifted one)."""
    from emotional_avatar.expression.calibration import calibrate
    from emotional_avatar.expression.features import make_neutral
    from emotional_avatar.expression.persist import save
    from emotional_avatar.landmarks import indices as ix

    marks = _track(shared(SMILE))
    takes = {"neutral": np.arange(17) * 2 // 17, "happy": np.arange(48) * 2 // 48}
    classifier = calibrate({"neutral": marks[0:17], "happy": marks[20:68]}, takes=takes)[0]
    truth = classifier.neutral
    moved = truth.landmarks.copy()
    span = np.linalg.norm(moved[ix.RIGHT_EYE_OUTER] - moved[ix.LEFT_EYE_OUTER])
    for i in (ix.RIGHT_BROW_INNER, ix.LEFT_BROW_INNER):
        moved[i, 1] += SHIFT * span                 # image y grows downwards
    classifier.neutral = make_neutral(moved)
    path = tmp_path_factory.mktemp("adapt") / "shifted.json"
    save(classifier, path)
    return truth, classifier.neutral, str(path)


def _distance(neutral, truth) -> float:
    """The largest feature difference between two neutrals, in eye spans."""
    return float(np.abs(neutral.measures - truth.measures).max() / truth.size)


@pytest.fixture
def live(ext):
    from importlib import import_module

    module = import_module(f"{ext.__name__}.operators.live")
    yield module
    module.stop_live()


def _live_scene(calibration_path, adapt):
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind, settings.video_path = 'VIDEO', str(shared(SMILE))
    settings.loop_video, settings.show_preview = True, False
    settings.calibration_path, settings.adapt_neutral = calibration_path, adapt
    return settings


def _run_live(live, until, timeout=90):
    """Start Live and drive its modal with timer events until ``until(run)``; returns the run, stopped."""
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = live.active_run()
    deadline = time.monotonic() + timeout
    while not until(run) and time.monotonic() < deadline:
        assert run.operator.modal(bpy.context, TIMER) == {'PASS_THROUGH'}, run.session.error
        time.sleep(1 / 60)
    return run


def test_live_adapts_a_shifted_neutral_toward_the_true_one_and_the_panel_counts(ext, empty_scene, live,
                                                                              calibration):
    truth, shifted, path = calibration
    make_avatar()
    settings = _live_scene(path, adapt=True)
    run = _run_live(live, lambda run: bpy.context.scene.emotional_avatar.live_neutral_adapted >= 40)
    analyzer = run.session.analyzer
    assert analyzer.adapt_neutral and settings.live_neutral_adapted >= 40, (settings.live_neutral_adapted,
                                                                           run.session.error)
    labels = draw(bpy.types.VIEW3D_PT_emotional_avatar_live).labels()
    assert f"Neutral adapted on {settings.live_neutral_adapted} frames" in labels
    live.stop_live()
    # the count on the panel is the analyzer's own (read from the worker's results, a tick behind at most)
    assert 0 < settings.live_neutral_adapted <= analyzer.adaptation.frames
    before, after = _distance(shifted, truth), _distance(analyzer.neutral, truth)
    # 0.0127 -> ~0.008 eye spans after ~45 frames at the rate of 1% a frame
    assert before > 0.01 and after < 0.8 * before, (before, after)
    assert np.array_equal(analyzer.adaptation.base.landmarks, shifted.landmarks)   # it started from the file's


def test_live_without_the_setting_keeps_the_calibrations_neutral(ext, empty_scene, live, calibration):
    truth, shifted, path = calibration
    make_avatar()
    settings = _live_scene(path, adapt=False)
    run = _run_live(live, lambda run: run.applied >= 40)
    analyzer = run.session.analyzer
    assert run.applied >= 40, run.session.error
    assert settings.live_neutral_adapted == -1
    assert "Neutral adapted" not in draw(bpy.types.VIEW3D_PT_emotional_avatar_live).labels()
    live.stop_live()
    assert not analyzer.adapt_neutral and analyzer.adaptation is None
    assert np.array_equal(analyzer.neutral.landmarks, shifted.landmarks)


def test_the_setting_is_ignored_and_greyed_out_without_a_calibration(ext, empty_scene, live, calibration):
    settings = _live_scene("", adapt=True)
    assert not live.adapts_neutral(settings)
    settings.calibration_path = calibration[2]
    assert live.adapts_neutral(settings)

    class Layout(RecordingLayout):
        """Records whether each property is drawn in an enabled layout."""

        enabled = True

        def _child(self, kind):
            self.calls.append((kind, None))
            return Layout(self.calls)

        def prop(self, data, name, **kw):
            super().prop(data, name, **kw)
            self.calls.append(("enabled", (name, self.enabled)))

    def enabled(path):
        settings.calibration_path = path
        layout = Layout()
        bpy.types.VIEW3D_PT_emotional_avatar_live.draw(type("Panel", (), {"layout": layout})(), bpy.context)
        return dict(v for k, v in layout.calls if k == "enabled")["adapt_neutral"]

    assert enabled(calibration[2]) and not enabled("")
    tooltip = settings.bl_rna.properties["adapt_neutral"].description
    assert "another session" in tooltip and "Needs a calibration" in tooltip


@pytest.fixture
def bake(ext):
    from importlib import import_module

    module = import_module(f"{ext.__name__}.operators.bake")
    yield module
    module.stop_bake()


def _modal_bake(bake, **kw):
    """A modal bake of the man's video (the panel's path), driven to its end: (run, the EA happy keys)."""
    assert bpy.ops.avatar.bake_video('EXEC_DEFAULT', filepath=str(shared(SMILE)), run_modal=True,
                                     **kw) == {'RUNNING_MODAL'}
    run = bake.active_bake()
    result, deadline = {'PASS_THROUGH'}, time.monotonic() + 120
    while result == {'PASS_THROUGH'} and time.monotonic() < deadline:
        result = run.operator.modal(bpy.context, TIMER)
        time.sleep(1 / 60)
    assert result == {'FINISHED'}, bpy.context.scene.emotional_avatar.bake_message
    curve = next(fc for fc in _fcurves(bpy.data.objects["Avatar Head"].data.shape_keys)
                 if fc.data_path == 'key_blocks["EA happy"].value')
    values = np.empty(len(curve.keyframe_points) * 2, np.float32)
    curve.keyframe_points.foreach_get("co", values)
    return run, values.reshape(-1, 2)[:, 1]


def _fcurves(id_data):
    from bpy_extras import anim_utils

    anim = id_data.animation_data
    if hasattr(anim.action, "fcurves") and bpy.app.version < (5, 0, 0):
        return anim.action.fcurves
    return anim_utils.action_get_channelbag_for_slot(anim.action, anim.action_slot).fcurves


def test_bake_honours_the_setting_from_the_panel(ext, empty_scene, bake, calibration):
    truth, shifted, path = calibration
    make_avatar()
    settings = bpy.context.scene.emotional_avatar
    settings.video_path, settings.calibration_path, settings.adapt_neutral = str(shared(SMILE)), path, True

    class Layout(RecordingLayout):
        def operator(self, idname, **kw):
            self.props = super().operator(idname, **kw)
            return self.props

    layout = Layout()
    bpy.types.VIEW3D_PT_emotional_avatar_bake.draw(type("Panel", (), {"layout": layout})(), bpy.context)
    assert layout.props.values["adapt_neutral"] is True          # the panel's button carries the setting

    run, adapted = _modal_bake(bake, calibration=path, adapt_neutral=True)
    assert run.analyzer.adapt_neutral and run.analyzer.adaptation.frames > 10
    assert settings.bake_message.endswith(f"; the neutral adapted on {run.analyzer.adaptation.frames} frames")
    assert _distance(run.analyzer.neutral, truth) < _distance(shifted, truth)
    run, plain = _modal_bake(bake, calibration=path, adapt_neutral=False)
    assert not run.analyzer.adapt_neutral and "adapted" not in settings.bake_message
    assert np.array_equal(run.analyzer.neutral.landmarks, shifted.landmarks)
    assert len(adapted) == len(plain) == 72 and not np.allclose(adapted, plain, atol=1e-6)
    # without a calibration the setting is ignored
    run, _ = _modal_bake(bake, adapt_neutral=True)
    assert not run.analyzer.adapt_neutral
