"""One registry for live mode, bake, calibration and set-up: one webcam user and one key writer at a time."""

import bpy
import pytest

from panelkit import make_avatar
from testdata import shared


@pytest.fixture
def modules(ext):
    from importlib import import_module

    names = ("live", "bake", "calibrate", "running")
    found = {n: import_module(f"{ext.__name__}.operators.{n}") for n in names}
    yield found
    found["live"].stop_live()
    found["calibrate"].stop_calibration()
    found["bake"].stop_bake()


def _video(path):
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind, settings.video_path, settings.loop_video = 'VIDEO', str(path), True
    settings.calibration_countdown = 5.0            # the calibration waits: it holds the webcam meanwhile
    return settings


def test_live_mode_keeps_calibration_bake_and_setup_out(modules, empty_scene):
    make_avatar(accessories=False)
    _video(shared("video", "smile_neutral_640x360.mp4"))
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    with pytest.raises(Exception, match="live mode is running and uses the webcam: stop it first"):
        modules["calibrate"].start_calibration(bpy.context)
    with pytest.raises(RuntimeError, match="live mode is running and uses the keys"):
        bpy.ops.avatar.setup_avatar()
    with pytest.raises(Exception, match="live mode is running and uses the keys"):
        modules["bake"].refuse_if_busy()
    modules["live"].stop_live()
    assert modules["running"].running(modules["running"].LIVE) is None


def test_a_calibration_keeps_live_mode_off_the_webcam_but_not_a_bake(modules, empty_scene):
    make_avatar(accessories=False)
    _video(shared("video", "smile_neutral_640x360.mp4"))
    run = modules["calibrate"].start_calibration(bpy.context)
    assert modules["calibrate"].active_calibration() is run
    with pytest.raises(RuntimeError, match="a calibration is running and uses the webcam"):
        bpy.ops.avatar.live('EXEC_DEFAULT')
    assert modules["live"].active_run() is None
    modules["bake"].refuse_if_busy()               # a bake reads a file, not the webcam: allowed
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    modules["calibrate"].stop_calibration()
    assert modules["running"].running(modules["running"].CALIBRATION) is None
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}


def test_the_registry_rule(ext):
    import importlib

    running = importlib.import_module("emotional_avatar_extension.operators.running")
    job = object()
    running.claim(running.BAKE, job)
    try:
        running.refuse(running.CALIBRATION)
        with pytest.raises(Exception, match="a bake is running and uses the keys: wait for it or cancel it first"):
            running.refuse(running.LIVE)
        with pytest.raises(Exception, match="a bake is running"):
            running.claim(running.BAKE, object())
        running.release(running.BAKE, object())      # someone else's release leaves it
        assert running.running(running.BAKE) is job
    finally:
        running.release(running.BAKE, job)
    assert running.running(running.BAKE) is None
