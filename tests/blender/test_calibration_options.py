"""What a calibration from the panel learns: the pose-compensated geometry and the expression network's output
by default (*With the Expression Network* on), the geometry alone when it is switched off."""

from panelkit import run_panel_calibration


def test_panel_calibrations_compensate_the_pose_and_add_the_network_unless_switched_off(ext, empty_scene):
    import bpy

    from emotional_avatar.expression.persist import load

    assert bpy.context.scene.emotional_avatar.calibration_network, "the network is on by default"
    default = load(run_panel_calibration("smile_neutral_640x360.mp4").out_path)
    assert default.uses_head_pose and default.uses_appearance
    plain = load(run_panel_calibration("smile_neutral_640x360.mp4", calibration_network=False).out_path)
    assert plain.uses_head_pose and not plain.uses_appearance
