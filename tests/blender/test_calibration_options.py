"""What a calibration from the panel learns: the pose-compensated geometry by default, the expression
network's output too when *With the Expression Network* is on."""

from panelkit import run_panel_calibration


def test_panel_calibrations_compensate_the_pose_and_add_the_network_on_request(ext, empty_scene):
    from emotional_avatar.expression.persist import load

    plain = load(run_panel_calibration("smile_neutral_640x360.mp4", calibration_network=False).out_path)
    assert plain.uses_head_pose and not plain.uses_appearance
    with_network = load(run_panel_calibration("smile_neutral_640x360.mp4", calibration_network=True).out_path)
    assert with_network.uses_head_pose and with_network.uses_appearance
