"""Every sidebar operator executed (EXEC_DEFAULT) on real data: the default avatar and the shared videos."""

import json
import time

import numpy as np
import bpy
import pytest

from panelkit import ESC, drive_modal, make_avatar, our_threads
from testdata import shared

SMILE = "video/smile_neutral_640x360.mp4"       # neutral 0-16, transition 17-19, happy 20-67 (bench/labels)


@pytest.fixture
def calibrate(ext):
    from importlib import import_module

    module = import_module(f"{ext.__name__}.operators.calibrate")
    yield module
    module.stop_calibration()


def _calibration_scene(tmp_path, frames=8, countdown=0.3):
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind = 'VIDEO'
    settings.video_path = str(shared(SMILE))
    settings.calibration_classes = (True, True, False, False, False)   # the video has neutral and happy only
    settings.calibration_frames = frames
    settings.calibration_countdown = countdown
    settings.calibration_takes = 1          # the smile video has one neutral stretch: one take each
    settings.calibration_path = str(tmp_path / "me.json")
    return settings


def test_calibration_wizard_records_trains_and_saves(ext, empty_scene, calibrate, tmp_path):
    # 0.3 s countdown at 30 fps: neutral recorded from frames 9-16, happy from 26-33 (after its countdown)
    settings = _calibration_scene(tmp_path)
    assert bpy.ops.avatar.calibrate('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = calibrate.active_calibration()
    stages = set()

    def done():
        stages.add(settings.calibration_stage)
        return False
    assert drive_modal(run.operator, until=done, timeout=60) == {'FINISHED'}
    assert {"countdown", "recording"} <= stages
    assert run.wizard.landmarks["neutral"] and len(run.wizard.landmarks["happy"]) == 8
    saved = tmp_path / "me.json"
    assert settings.calibration_path == str(saved) and saved.is_file()
    doc = json.loads(saved.read_text())
    assert doc["kind"] == "emotional_avatar.calibration" and sorted(set(doc["labels"])) == ["happy", "neutral"]
    report = json.loads(settings.calibration_report)
    assert report["classes"] == ["neutral", "happy"]
    assert np.array(report["confusion"]).sum() == 16
    assert settings.calibration_accuracy >= 0.9          # a smile against a relaxed face separates cleanly
    assert bpy.data.images.get("EA Camera Preview") is not None
    assert not settings.calibration_running and calibrate.active_calibration() is None
    assert our_threads() == []


def test_calibration_that_runs_out_of_video_fails_with_a_message(ext, empty_scene, calibrate, tmp_path):
    settings = _calibration_scene(tmp_path, frames=60)       # 60 happy frames: the 72-frame video has 48
    assert bpy.ops.avatar.calibrate('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = calibrate.active_calibration()
    assert drive_modal(run.operator, until=lambda: False, timeout=60) == {'CANCELLED'}
    assert "source ended before the calibration was complete" in json.loads(settings.calibration_report)["error"]
    assert not (tmp_path / "me.json").exists() and our_threads() == []


def test_calibration_stops_on_esc_and_the_stop_operator(ext, empty_scene, calibrate, tmp_path):
    settings = _calibration_scene(tmp_path, countdown=2.0)
    settings.source_kind = 'VIDEO'
    for how in ("esc", "stop"):
        assert bpy.ops.avatar.calibrate('EXEC_DEFAULT') == {'RUNNING_MODAL'}
        run = calibrate.active_calibration()
        drive_modal(run.operator, until=lambda: settings.calibration_stage == "countdown", timeout=20)
        if how == "esc":
            assert run.operator.modal(bpy.context, ESC) == {'CANCELLED'}
        else:
            assert bpy.ops.avatar.calibrate_stop('EXEC_DEFAULT') == {'FINISHED'}
        assert calibrate.active_calibration() is None and not run.wizard.alive and our_threads() == []
        assert run.wizard.status.stage == "stopped" and not (tmp_path / "me.json").exists()


def test_live_with_the_calibration_and_bake_the_video(ext, empty_scene, calibrate, tmp_path):
    from importlib import import_module

    live = import_module(f"{ext.__name__}.operators.live")
    settings = _calibration_scene(tmp_path)
    assert bpy.ops.avatar.calibrate('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    assert drive_modal(calibrate.active_calibration().operator, until=lambda: False, timeout=60) == {'FINISHED'}
    head = make_avatar()
    settings.show_preview, settings.loop_video = False, False
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = live.active_run()
    assert drive_modal(run.operator, until=lambda: False, timeout=30) == {'FINISHED'}
    assert run.session.analyzer.classifier.classes_ == ("happy", "neutral")   # the user's own classifier
    assert run.applied > 30

    op = bpy.ops.avatar.bake_video('EXEC_DEFAULT', filepath=settings.video_path,
                                   calibration=settings.calibration_path, frame_start=1)
    assert op == {'FINISHED'}
    action = head.data.shape_keys.animation_data.action
    assert action is not None
    happy = bpy.context.scene.frame_end
    assert happy >= 55                           # 72 frames at 30 fps on a 24 fps timeline
    bpy.context.scene.frame_set(1)
    start = head.data.shape_keys.key_blocks["EA happy"].value
    bpy.context.scene.frame_set(45)               # 1.83 s: video frame 55, smiling
    assert head.data.shape_keys.key_blocks["EA happy"].value > start + 0.2


def test_register_accessory_rebinds_a_default_accessory(ext, empty_scene):
    head = make_avatar(accessories=True)
    beard = bpy.data.objects["Avatar Head Beard"]
    before = json.loads(beard["emotional_avatar_binding"])
    beard.select_set(True)
    head.select_set(True)
    bpy.context.view_layer.objects.active = head
    assert bpy.ops.avatar.register_accessory('EXEC_DEFAULT', rule='vertex') == {'FINISHED'}
    after = json.loads(beard["emotional_avatar_binding"])
    assert after != before and beard.parent is head
