"""The "Precise Landmarks" preference: uncalibrated live mode and new calibrations follow it; a calibration
keeps the setting it was recorded with. "Fast Expression Network": live mode and bake read the network on
every other frame."""

import numpy as np

from panelkit import run_panel_calibration


class _Prefs:
    """Stand-in for the add-on preferences (the bpy module registers no add-on entry for them)."""

    camera_backend = 'AUTO'
    default_smoothing = 0.5

    def __init__(self, precise, fast_network=False):
        self.precise_landmarks = precise
        self.fast_network = fast_network


def test_precise_landmarks_off_gives_one_crop_and_the_calibration_keeps_it(ext, empty_scene, monkeypatch):
    import bpy
    import emotional_avatar_extension.properties as properties
    from emotional_avatar_extension.operators import live
    from emotional_avatar.landmarks.tracker import CROP_SHIFTS

    settings = bpy.context.scene.emotional_avatar
    assert properties.landmark_crop_shifts() == CROP_SHIFTS          # no preferences stored: the default
    monkeypatch.setattr(properties, "preferences", lambda context=None: _Prefs(False))
    assert properties.landmark_crop_shifts() == (0.0,)
    settings.calibration_path = ""
    assert live.analyzer_factory(settings)().tracker.crop_shifts == (0.0,)

    wizard = run_panel_calibration("smile_neutral_640x360.mp4", frames=3)
    from emotional_avatar.expression.persist import load

    recorded = load(wizard.out_path)
    assert recorded.crop_shifts == (0.0,)
    # with the preference back on, the calibration still decides how live mode tracks
    monkeypatch.setattr(properties, "preferences", lambda context=None: _Prefs(True))
    settings.calibration_path = str(wizard.out_path)
    assert live.analyzer_factory(settings)().tracker.crop_shifts == (0.0,)
    assert np.isfinite(recorded.X).all()


def test_fast_expression_network_reads_the_network_every_other_frame_in_live_mode_and_bake(ext, empty_scene,
                                                                                          monkeypatch):
    import bpy
    import emotional_avatar_extension.properties as properties
    from emotional_avatar_extension.operators import jobs, live

    settings = bpy.context.scene.emotional_avatar
    settings.calibration_path = ""
    assert properties.network_every() == 1 and live.analyzer_factory(settings)().network_every == 1
    monkeypatch.setattr(properties, "preferences", lambda context=None: _Prefs(True, fast_network=True))
    assert properties.network_every() == properties.FAST_NETWORK_EVERY == 2
    assert live.analyzer_factory(settings)().network_every == 2
    assert jobs.network_every() == 2            # the batch bake reads the same preference


def test_a_bake_takes_its_own_crop_and_network_settings_over_the_preferences(ext, empty_scene, monkeypatch,
                                                                              tmp_path):
    """bake --one-crop --network-every 2 (jobs.bake_onto's crop_shifts and network_frames) win over the
    preferences; without them the preferences decide."""
    import importlib

    import cv2
    import emotional_avatar_extension.properties as properties
    from emotional_avatar_extension.operators import jobs
    from testdata import shared

    analyzer_module = importlib.import_module("emotional_avatar_extension.emotional_avatar.expression.analyzer")
    made = []

    class Recording(analyzer_module.ExpressionAnalyzer):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append((self.tracker.crop_shifts, self.network_every))

    monkeypatch.setattr(analyzer_module, "ExpressionAnalyzer", Recording)
    frames = tmp_path / "frames"
    frames.mkdir()
    video = cv2.VideoCapture(str(shared("video", "smile_neutral_640x360.mp4")))
    for i in range(3):
        ok, bgr = video.read()
        assert ok
        cv2.imwrite(str(frames / f"{i:03d}.png"), bgr)
    video.release()
    obj = jobs.default_scene(False)
    jobs.bake_onto(obj, frames, crop_shifts=(0.0,), network_frames=2, log=lambda *_: None)
    monkeypatch.setattr(properties, "preferences", lambda context=None: _Prefs(True, fast_network=True))
    jobs.bake_onto(obj, frames, log=lambda *_: None)
    from emotional_avatar.landmarks.tracker import CROP_SHIFTS

    assert made == [((0.0,), 2), (CROP_SHIFTS, 2)]
