"""Live mode under the bpy module: modal() driven with stand-in timer events from a real video."""

import time

import numpy as np
import bpy
import pytest

from panelkit import ESC, TIMER, drive_modal, make_avatar, our_threads
from testdata import shared

SMILE = "video/smile_neutral_640x360.mp4"       # neutral 0-16, happy 20-67, neutral 70-71 (bench/labels)


@pytest.fixture
def live(ext):
    from importlib import import_module

    module = import_module(f"{ext.__name__}.operators.live")
    yield module
    module.stop_live()                          # whatever a failing test left running


def _video_scene(path, loop=False, preview=True):
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind = 'VIDEO'
    settings.video_path = str(path)
    settings.loop_video = loop
    settings.show_preview = preview
    return settings


def test_live_modal_moves_the_face_and_esc_releases_everything(ext, empty_scene, live):
    head = make_avatar(accessories=True)
    beard = bpy.data.objects["Avatar Head Beard"]
    # looped: live mode drops frames to stay current, and on a loaded machine the 72-frame clip ended before
    # 50 were applied (a CI run with other jobs beside it)
    settings = _video_scene(shared(SMILE), loop=True)
    settings.mirror_mix = 0.5                   # both paths: emotion keys and the live key
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = live.active_run()
    assert run is not None and run.timer is not None and run.operator is not None
    keys = head.data.shape_keys.key_blocks
    happy, live_key = [], []
    deadline = time.monotonic() + 30
    while run.applied < 50 and time.monotonic() < deadline:
        assert run.operator.modal(bpy.context, TIMER) == {'PASS_THROUGH'}
        happy.append(keys["EA happy"].value)
        live_key.append(keys["EA live"].value)
        time.sleep(1 / 60)
    assert run.applied >= 50, run.session.error
    assert settings.live_running
    # the video smiles from frame 20 on: the happy key rises from ~0 to well above it
    assert happy[0] < 0.05 and max(happy) > 0.3, (happy[0], max(happy))
    assert live_key[-1] == 0.5 and set(live_key) <= {0.0, 0.5}
    live_co = np.empty(len(head.data.vertices) * 3, np.float32)
    keys["EA live"].points.foreach_get("co", live_co)
    basis = np.empty_like(live_co)
    keys["Basis"].points.foreach_get("co", basis)
    assert np.abs(live_co - basis).max() > 1e-4          # the mirrored motion reached the mesh
    assert beard.data.shape_keys.key_blocks["EA happy"].value == pytest.approx(keys["EA happy"].value)
    # the head's turn (the head-turn empty's rotation: the neck bends) and the templates' mix go through
    # drivers while live (no notifier per frame); Blender's event loop evaluates them, the bpy module only when asked
    control = run.avatar.control
    assert {d.data_path for d in control.animation_data.drivers} == {"rotation_quaternion"} and not _drivers(head)
    bpy.context.view_layer.update()
    assert control.rotation_quaternion.angle > 1e-4      # head rotation applied
    assert head.matrix_world == run.avatar.rest_matrix   # to the control: the object and its shoulders stay
    assert settings.live_label in ("happy", "neutral") and settings.live_fps > 5
    assert 0 < settings.live_latency_ms < 1000
    image = bpy.data.images["EA Camera Preview"]
    assert tuple(image.size) == (320, 180) and run.previews >= 2
    pixels = np.empty(320 * 180 * 4, np.float32)
    image.pixels.foreach_get(pixels)
    assert pixels.reshape(-1, 4)[:, :3].std() > 0.05    # a picture, not a blank
    assert np.median(run.tick_seconds) < 0.005           # main-thread work per tick

    session = run.session
    assert "emotional-avatar-live" in our_threads()
    assert run.operator.modal(bpy.context, ESC) == {'CANCELLED'}
    assert live.active_run() is None and run.timer is None and not settings.live_running
    assert not session.alive and not session.capture._thread.is_alive()
    assert session._stamped.source._video is None        # the video (the camera's stand-in) is released
    assert our_threads() == []
    assert keys["EA happy"].value == 0.0 and head.matrix_world == run.avatar.rest_matrix
    assert control.rotation_quaternion.angle < 1e-6
    assert not _drivers(head) and not _drivers(control) and "ea_live_pose" not in control


def test_live_ends_with_the_video_and_reports(ext, empty_scene, live):
    make_avatar()
    _video_scene(shared(SMILE), preview=False)
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = live.active_run()
    result = drive_modal(run.operator, until=lambda: False, timeout=30)
    assert result == {'FINISHED'} and run.last_report[0] == 'INFO'
    assert run.applied > 30 and run.session.state == "ended"
    assert live.active_run() is None and our_threads() == [] and bpy.data.images.get("EA Camera Preview") is None


class _FailingCamera:
    """A real video that fails like a camera unplugged after ``n`` frames (CameraSource's error)."""

    def __init__(self, path, n):
        from emotional_avatar.live.paced import PacedSource

        self.source, self.n = PacedSource(path), n
        self.released = False

    def read(self):
        from emotional_avatar.errors import InvalidInputError

        if self.n == 0:
            raise InvalidInputError("camera 0 stopped delivering frames")
        self.n -= 1
        return self.source.read()

    def release(self):
        self.released = True
        self.source.release()


def test_lost_camera_ends_live_with_an_error_report(ext, empty_scene, live, monkeypatch):
    make_avatar()
    _video_scene(shared(SMILE))
    cameras = []
    monkeypatch.setattr(live, "source_factory",
                        lambda settings, paced=True: lambda: cameras.append(_FailingCamera(shared(SMILE), 12))
                        or cameras[-1])
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = live.active_run()
    assert drive_modal(run.operator, until=lambda: False, timeout=30) == {'CANCELLED'}
    assert run.last_report == ('ERROR', "Live mode stopped, the source was lost: camera 0 stopped delivering frames")
    assert run.applied >= 5
    assert cameras[0].released and our_threads() == [] and live.active_run() is None
    assert "stopped delivering" in bpy.context.scene.emotional_avatar.live_message


def test_stop_operator_file_load_and_unregister_stop_live(ext, empty_scene, live):
    make_avatar()
    _video_scene(shared(SMILE), loop=True, preview=False)
    for how in ("stop", "load", "unregister"):
        if how == "unregister":                 # after the file load: a new avatar
            make_avatar()
            _video_scene(shared(SMILE), loop=True, preview=False)
        assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
        run = live.active_run()
        drive_modal(run.operator, until=lambda: run.applied >= 3, timeout=20)
        assert run.applied >= 3
        operator = run.operator
        if how == "stop":
            assert bpy.ops.avatar.live_stop('EXEC_DEFAULT') == {'FINISHED'}
        elif how == "load":
            bpy.ops.wm.read_factory_settings(use_empty=True)         # load_pre / load_post handlers
        else:
            ext.unregister()
            assert not hasattr(bpy.types.Scene, "emotional_avatar")
            assert not any("live" in getattr(h, "__module__", "") for h in bpy.app.handlers.load_pre)
            ext.register()
        assert live.active_run() is None and not run.session.alive and run.timer is None, how
        assert our_threads() == [], how
        if how == "stop":
            assert operator.modal(bpy.context, TIMER) == {'CANCELLED'}      # the orphaned handler ends too


def _drivers(id_data) -> list[str]:
    anim = id_data.animation_data
    return [d.data_path for d in anim.drivers] if anim is not None else []


def test_a_file_saved_during_live_mode_keeps_no_live_drivers(ext, empty_scene, live, tmp_path):
    """Live mode drives the head and the templates through drivers; a save must never keep them."""
    from mathutils import Quaternion

    head = make_avatar(accessories=True)
    assert bpy.ops.avatar.apply_templates('EXEC_DEFAULT') == {'FINISHED'}
    mode = head.rotation_mode
    _video_scene(shared(SMILE), loop=True, preview=False)
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = live.active_run()
    drive_modal(run.operator, until=lambda: run.applied >= 3, timeout=20)
    trees = [m.node_tree for m in head.data.materials if m is not None and m.node_tree is not None]
    control = run.avatar.control                                          # the head-turn empty
    assert _drivers(control) and any(_drivers(t) for t in trees)         # both go through drivers
    turn = Quaternion(control["ea_live_pose"])                            # the turn the drivers show
    path = tmp_path / "during_live.blend"
    assert bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True) == {'FINISHED'}
    assert not _drivers(control) and "ea_live_pose" not in control        # suspended for the save
    assert control.rotation_quaternion.rotation_difference(turn).angle < 1e-5     # the head stays turned
    drive_modal(run.operator, until=lambda: run.applied >= 6, timeout=20)
    assert _drivers(control)                                              # back with the next frame
    live.stop_live()
    assert head.rotation_mode == mode and not _drivers(head) and not any(_drivers(t) for t in trees)
    assert not _drivers(control) and "ea_live_pose" not in control and "ea_live_templates" not in head
    bpy.ops.wm.open_mainfile(filepath=str(path))
    saved = bpy.data.objects["Avatar Head"]
    assert not _drivers(saved) and "ea_live_pose" not in saved and "ea_live_templates" not in saved
    saved_control = next(c for c in saved.children if c.type == 'EMPTY')
    assert not _drivers(saved_control) and "ea_live_pose" not in saved_control
    assert not any(_drivers(m.node_tree) for m in saved.data.materials if m is not None and m.node_tree)


def test_a_users_driver_on_the_head_turn_is_left_alone(ext, empty_scene, live):
    """Where the user drives the head-turn empty's rotation, live mode writes the rotation directly instead."""
    from emotional_avatar.animation.driver import DriveFrame
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar

    head = make_avatar()
    avatar = LiveAvatar(head)
    control = avatar.control
    driver = control.driver_add("rotation_quaternion", 3).driver
    driver.type, driver.expression = 'SCRIPTED', "0.0"
    values = {name: 0.0 for name in avatar.keys}
    quarter = np.array([np.cos(np.pi / 16), 0, np.sin(np.pi / 16), 0])
    for _ in range(2):
        avatar.apply(DriveFrame(values, None, quarter, "neutral", True))
    assert _drivers(control) == ["rotation_quaternion"] and avatar._pose.refused and not avatar._pose.installed
    assert control.rotation_quaternion[2] == pytest.approx(quarter[2], abs=1e-6)   # turned all the same
    avatar.restore()
    assert _drivers(control) == ["rotation_quaternion"] and control.rotation_quaternion[2] == 0.0


def test_a_users_driver_on_an_old_heads_location_is_left_alone(ext, empty_scene, live):
    """A face set up before the head-turn empty turns as an object; a user's driver there is written around."""
    from emotional_avatar.animation.driver import DriveFrame
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar
    from emotional_avatar_extension.operators.adapters.head_turn import MODIFIER, control_of

    head = make_avatar()
    bpy.data.objects.remove(control_of(head))                             # as an older set-up left it
    for obj in [head, *head.children]:
        obj.modifiers.remove(obj.modifiers[MODIFIER])
    driver = head.driver_add("location", 0).driver
    driver.type, driver.expression = 'SCRIPTED', "0.0"
    avatar = LiveAvatar(head)
    values = {name: 0.0 for name in avatar.keys}
    quarter = np.array([np.cos(np.pi / 16), 0, np.sin(np.pi / 16), 0])
    for _ in range(2):
        avatar.apply(DriveFrame(values, None, quarter, "neutral", True))
    assert _drivers(head) == ["location"] and avatar._pose.refused and not avatar._pose.installed
    assert head.matrix_world != avatar.rest_matrix                        # turned all the same
    avatar.restore()
    assert _drivers(head) == ["location"] and head.matrix_world == avatar.rest_matrix
