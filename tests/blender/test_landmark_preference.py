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
