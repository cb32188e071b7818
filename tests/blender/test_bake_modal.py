"""The modal Bake Video under the bpy module: modal() driven with stand-in timer events, a real video.

The bpy module has no window, so INVOKE falls back to execute; ``run_modal=True`` takes the path
invoke takes (worker thread, timer, modal handler) so the tests can drive it.
"""

import time

import numpy as np
import bpy
import pytest

from panelkit import ESC, TIMER, draw, drive_modal, make_avatar, our_threads
from testdata import shared

SMILE = "video/smile_neutral_640x360.mp4"       # 72 frames at 30 fps: neutral 0-16, happy 20-67


@pytest.fixture
def bake(ext):
    from importlib import import_module

    module = import_module(f"{ext.__name__}.operators.bake")
    yield module
    module.stop_bake()                          # whatever a failing test left running
    import_module(f"{ext.__name__}.operators.live").stop_live()


@pytest.fixture(scope="module")
def avatar_file(ext, tmp_path_factory):
    """A saved .blend with the default avatar and its four accessories, set up (made once)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    make_avatar(accessories=True)
    path = tmp_path_factory.mktemp("bake") / "avatar.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return str(path)


def _open(path):
    bpy.ops.wm.open_mainfile(filepath=path)
    head = bpy.data.objects["Avatar Head"]
    bpy.context.view_layer.objects.active = head
    return head


def _bake_args(**kw):
    return dict(filepath=str(shared(SMILE)), mirror_mix=0.5, frame_start=1, **kw)


def _fcurves(id_data):
    """data_path[index] -> keyframe points (frame, value) of ``id_data``'s action (layered in Blender 5)."""
    from bpy_extras import anim_utils

    anim = id_data.animation_data
    if anim is None or anim.action is None:
        return {}
    action = anim.action
    if hasattr(action, "fcurves") and bpy.app.version < (5, 0, 0):
        fcurves = action.fcurves
    else:
        fcurves = anim_utils.action_get_channelbag_for_slot(action, anim.action_slot).fcurves
    out = {}
    for fc in fcurves:
        co = np.empty(len(fc.keyframe_points) * 2, np.float32)
        fc.keyframe_points.foreach_get("co", co)
        out[f"{fc.data_path}[{fc.array_index}]"] = co.reshape(-1, 2)
    return out


def _all_keys():
    """Every key the bake writes: the head object, and the shape keys of the face and its accessories."""
    keys = {"Avatar Head": _fcurves(bpy.data.objects["Avatar Head"])}
    for obj in bpy.data.objects:
        if obj.type == 'MESH' and obj.data.shape_keys is not None:
            keys[obj.name + " keys"] = _fcurves(obj.data.shape_keys)
    return keys


def _untouched(head):
    """No animation anywhere a bake writes: the head, the face's and every accessory's shape keys."""
    return head.animation_data is None and all(
        o.data.shape_keys is None or o.data.shape_keys.animation_data is None
        for o in bpy.data.objects if o.type == 'MESH')


def test_modal_bake_writes_the_keys_the_synchronous_bake_writes(ext, avatar_file, bake):
    _open(avatar_file)
    assert bpy.ops.avatar.bake_video('EXEC_DEFAULT', **_bake_args()) == {'FINISHED'}
    sync_keys, sync_end = _all_keys(), bpy.context.scene.frame_end

    head = _open(avatar_file)
    settings = bpy.context.scene.emotional_avatar
    assert bpy.ops.avatar.bake_video('EXEC_DEFAULT', **_bake_args(run_modal=True)) == {'RUNNING_MODAL'}
    run = bake.active_bake()
    assert run is not None and run.timer is not None and run.operator is not None
    assert "emotional-avatar-bake" in our_threads() and _untouched(head)
    seen, tick_seconds = set(), []
    result = {'PASS_THROUGH'}
    deadline = time.monotonic() + 120
    while result == {'PASS_THROUGH'} and time.monotonic() < deadline:
        alive = run.thread.is_alive()
        t0 = time.perf_counter()
        result = run.operator.modal(bpy.context, TIMER)
        if alive and result == {'PASS_THROUGH'}:
            tick_seconds.append(time.perf_counter() - t0)
            seen.add(settings.bake_frames_done)
            assert settings.bake_running and settings.bake_frames_total == 72
        time.sleep(1 / 60)
    assert result == {'FINISHED'}, settings.bake_message
    assert len(seen - {0, 72}) >= 2                      # progress moved through the video
    assert np.median(tick_seconds) < 0.01                # the UI's share of a tick: a few property writes
    assert bake.active_bake() is None and our_threads() == [] and not settings.bake_running
    assert settings.bake_message.startswith("Baked 72 frames (72 with a face)")

    modal_keys = _all_keys()
    assert modal_keys.keys() == sync_keys.keys() and bpy.context.scene.frame_end == sync_end
    channels = 0
    for owner, curves in sync_keys.items():
        assert curves.keys() == modal_keys[owner].keys(), owner
        for path, points in curves.items():
            assert np.allclose(modal_keys[owner][path], points, atol=1e-5), (owner, path)
            channels += 1
    assert channels > 40 and any("EA mirror" in p for p in sync_keys["Avatar Head keys"])
    assert len(sync_keys["Avatar Head keys"]['key_blocks["EA happy"].value[0]']) == 72


@pytest.mark.parametrize("how", ["esc", "button", "load", "unregister"])
def test_a_cancelled_bake_ends_the_worker_and_writes_nothing(ext, avatar_file, bake, how):
    head = _open(avatar_file)
    scene = bpy.context.scene
    frame_end = scene.frame_end
    assert bpy.ops.avatar.bake_video('EXEC_DEFAULT', **_bake_args(run_modal=True)) == {'RUNNING_MODAL'}
    run = bake.active_bake()
    operator = run.operator
    drive_modal(operator, until=lambda: run.done >= 10, timeout=60)
    assert 10 <= run.done < 72 and run.thread.is_alive(), run.error
    if how == "esc":
        assert operator.modal(bpy.context, ESC) == {'CANCELLED'}
    elif how == "button":
        assert bpy.ops.avatar.bake_cancel('EXEC_DEFAULT') == {'FINISHED'}
    elif how == "load":
        bpy.ops.wm.read_factory_settings(use_empty=True)         # load_pre / load_post handlers
    else:
        ext.unregister()
        assert not any("bake" in getattr(h, "__module__", "") for h in bpy.app.handlers.load_pre)
        ext.register()
    assert bake.active_bake() is None and not run.thread.is_alive() and run.timer is None, how
    assert our_threads() == [] and run.report is None and run.cancelled
    if how == "button":
        assert operator.modal(bpy.context, TIMER) == {'CANCELLED'}      # the orphaned handler ends too
    if how in ("esc", "button"):
        assert _untouched(head) and scene.frame_end == frame_end
        settings = scene.emotional_avatar
        assert not settings.bake_running and settings.bake_message == "Bake cancelled: nothing was written"
        assert "avatar.bake_video" in draw(bpy.types.VIEW3D_PT_emotional_avatar_bake).operators()
    else:                                                                # the file on disk: never written
        assert _untouched(_open(avatar_file))


def test_one_bake_at_a_time_and_never_with_live_mode(ext, avatar_file, bake):
    from importlib import import_module

    from emotional_avatar.errors import AvatarError

    live = import_module(f"{ext.__name__}.operators.live")
    head = _open(avatar_file)
    assert bpy.ops.avatar.bake_video('EXEC_DEFAULT', **_bake_args(run_modal=True)) == {'RUNNING_MODAL'}
    run = bake.active_bake()
    for modal in (False, True):
        with pytest.raises(RuntimeError, match="A bake is running"):
            bpy.ops.avatar.bake_video('EXEC_DEFAULT', **_bake_args(run_modal=modal))
    with pytest.raises(RuntimeError, match="A bake is running"):
        bpy.ops.avatar.live('EXEC_DEFAULT')
    with pytest.raises(AvatarError, match="a bake is running"):
        live.start_live(bpy.context, head)                         # the check behind the poll, too
    assert bake.active_bake() is run and live.active_run() is None
    assert drive_modal(run.operator, until=lambda: False, timeout=120) == {'FINISHED'}

    settings = bpy.context.scene.emotional_avatar
    settings.source_kind, settings.video_path, settings.show_preview = 'VIDEO', str(shared(SMILE)), False
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    with pytest.raises(RuntimeError, match="Live mode is running"):
        bpy.ops.avatar.bake_video('EXEC_DEFAULT', **_bake_args())
    with pytest.raises(AvatarError, match="live mode is running"):
        bake.refuse_if_busy()
    live.stop_live()
    assert our_threads() == []


def test_bake_panel_shows_progress_and_cancel_while_baking(ext, avatar_file, bake):
    _open(avatar_file)
    settings = bpy.context.scene.emotional_avatar
    settings.video_path = str(shared(SMILE))
    idle = draw(bpy.types.VIEW3D_PT_emotional_avatar_bake)
    assert idle.operators() == ["avatar.bake_video"] and ("progress", "0 / 0 frames") not in idle.calls
    assert bpy.ops.avatar.bake_video('EXEC_DEFAULT', **_bake_args(run_modal=True)) == {'RUNNING_MODAL'}
    run = bake.active_bake()
    drive_modal(run.operator, until=lambda: run.done >= 5, timeout=60)
    running = draw(bpy.types.VIEW3D_PT_emotional_avatar_bake)
    assert running.operators() == ["avatar.bake_cancel"]
    progress = [text for kind, text in running.calls if kind == "progress"]
    assert len(progress) == 1 and progress[0].endswith(" / 72 frames") and not progress[0].startswith("0 ")
    assert "analyzing the video" in running.labels()
    assert bpy.ops.avatar.bake_cancel('EXEC_DEFAULT') == {'FINISHED'}
    after = draw(bpy.types.VIEW3D_PT_emotional_avatar_bake)
    assert after.operators() == ["avatar.bake_video"] and "nothing was written" in after.labels()


def test_a_failing_analysis_is_reported_and_writes_nothing(ext, avatar_file, bake, monkeypatch):
    from importlib import import_module

    # the class the extension's operators import (its package may be a separate copy of the core)
    ExpressionAnalyzer = import_module(f"{ext.__name__}.emotional_avatar.expression.analyzer").ExpressionAnalyzer
    head = _open(avatar_file)
    real, calls = ExpressionAnalyzer.analyze, []

    def analyze(self, *args, **kw):                  # the video breaks off after 20 frames
        calls.append(1)
        if len(calls) > 20:
            raise OSError("the file is truncated")
        return real(self, *args, **kw)
    monkeypatch.setattr(ExpressionAnalyzer, "analyze", analyze)
    assert bpy.ops.avatar.bake_video('EXEC_DEFAULT', **_bake_args(run_modal=True)) == {'RUNNING_MODAL'}
    run = bake.active_bake()
    assert drive_modal(run.operator, until=lambda: False, timeout=60) == {'CANCELLED'}
    assert "the file is truncated" in str(run.error) and our_threads() == [] and bake.active_bake() is None
    settings = bpy.context.scene.emotional_avatar
    assert not settings.bake_running and settings.bake_message.startswith("failed: ")
    assert _untouched(head)


def test_bake_without_a_video_says_so_and_writes_nothing(ext, avatar_file, bake):
    head = _open(avatar_file)
    before = _fcurves(head.data.shape_keys)
    with pytest.raises(RuntimeError, match="no video to bake: choose one in the Bake panel"):
        bpy.ops.avatar.bake_video('EXEC_DEFAULT', frame_start=1)
    assert bake.active_bake() is None and _fcurves(head.data.shape_keys) == before
