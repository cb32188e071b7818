"""The "Precise Landmarks" preference: uncalibrated live mode and new calibrations follow it; a calibration
keeps the setting it was recorded with."""

import numpy as np

from panelkit import run_panel_calibration


class _Prefs:
    """Stand-in for the add-on preferences (the bpy module registers no add-on entry for them)."""

    camera_backend = 'AUTO'
    default_smoothing = 0.5

    def __init__(self, precise):
        self.precise_landmarks = precise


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
