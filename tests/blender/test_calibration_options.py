"""What a calibration from the panel learns: the pose-compensated geometry by default, the expression
network's output too when *With the Expression Network* is on."""

from testdata import shared


def _calibrate(with_network):
    import bpy
    from emotional_avatar_extension.operators import calibrate
    from emotional_avatar.expression.persist import load

    settings = bpy.context.scene.emotional_avatar
    settings.source_kind = 'VIDEO'
    settings.video_path = str(shared("video", "sad_to_happy_640x360.mp4"))
    settings.calibration_frames, settings.calibration_countdown = 4, 0.0
    settings.calibration_classes = (True, True, False, False, False)
    settings.calibration_network = with_network
    run = calibrate.start_calibration(bpy.context)
    try:
        run.wizard._thread.join(90)
    finally:
        calibrate.stop_calibration()
    assert run.wizard.status.stage == "done", run.wizard.status.message
    return load(run.wizard.out_path)


def test_panel_calibrations_compensate_the_pose_and_add_the_network_on_request(ext, empty_scene):
    plain = _calibrate(False)
    assert plain.uses_head_pose and not plain.uses_appearance
    with_network = _calibrate(True)
    assert with_network.uses_head_pose and with_network.uses_appearance
