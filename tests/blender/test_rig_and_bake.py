"""Avatar Set-up, accessories, the per-frame apply and baking, on the default avatar and a real video."""

import numpy as np
import pytest
import bpy

from emotional_avatar.animation.driver import DriveFrame, DriveSettings
from emotional_avatar.animation.rig import AvatarRig
from testdata import shared

SMILE = ("video", "smile_neutral_640x360.mp4")
EA_KEYS = ["EA happy", "EA angry", "EA surprised", "EA sad", "EA detail brow narrow",
           "EA detail mouth open", "EA live"]


def _co(key):
    out = np.empty(len(key.data) * 3, dtype=np.float32)
    key.points.foreach_get("co", out)
    return out.reshape(-1, 3)


@pytest.fixture(scope="module")
def rigged(ext):
    """A saved .blend with the default avatar, its beard, topknot and eyebrows, set up (made once)."""
    import tempfile

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.avatar.add_default_avatar()
    head = bpy.context.active_object
    arkit_before = _co(head.data.shape_keys.key_blocks["jawOpen"]).copy()
    assert bpy.ops.avatar.add_default_accessories(beard=True) == {'FINISHED'}
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    path = tempfile.mkdtemp() + "/rigged.blend"
    bpy.ops.wm.save_as_mainfile(filepath=path)
    return path, arkit_before


def _open(path):
    bpy.ops.wm.open_mainfile(filepath=path)
    return bpy.data.objects["Avatar Head"]


def test_setup_writes_keys_group_and_rig(rigged):
    path, arkit_before = rigged
    head = _open(path)                                          # survives save and reload
    rig = AvatarRig.from_json(head["emotional_avatar_rig"])
    assert len(np.unique(rig.handle_vertices)) == 100
    keys = head.data.shape_keys.key_blocks
    assert all(name in keys for name in EA_KEYS)
    assert np.array_equal(_co(keys["jawOpen"]), arkit_before)   # the avatar's own keys untouched
    assert "EA Fixed" in head.vertex_groups and len(rig.fixed_vertices) > 50
    rest = _co(keys["Basis"])
    happy = _co(keys["EA happy"]) - rest
    assert np.abs(happy[rig.fixed_vertices]).max() == 0          # the fixed region stays put
    mouth = happy[rig.handle_vertices[40:60]]                   # outer lips: the smile lifts the corners
    assert mouth[:, 1].max() > 0.05


def test_accessories_carry_exact_counterparts_of_the_face_keys(rigged):
    from emotional_avatar_extension.operators.adapters.accessory_binding import accessories_of, follower_for

    head = _open(rigged[0])
    accessories = accessories_of(head)
    assert sorted(a.name for a in accessories) == ["Avatar Head Beard", "Avatar Head Eyebrows", "Avatar Head Lower Teeth",
                                                   "Avatar Head Tongue", "Avatar Head Topknot", "Avatar Head Upper Teeth"]
    face_keys = head.data.shape_keys.key_blocks
    for accessory in accessories:
        keys = accessory.data.shape_keys.key_blocks
        follower = follower_for(accessory)
        for name in ("EA happy", "jawOpen"):
            expected = follower.shape_key(_co(face_keys[name]) - _co(face_keys["Basis"]))
            assert np.allclose(_co(keys[name]) - _co(keys["Basis"]), expected, atol=1e-5)
    beard = next(a for a in accessories if "Beard" in a.name)
    jaw = _co(beard.data.shape_keys.key_blocks["jawOpen"]) - _co(beard.data.shape_keys.key_blocks["Basis"])
    assert jaw[:, 1].min() < -0.2                                # the beard drops with the jaw
    brows = next(a for a in accessories if "Eyebrows" in a.name).data.shape_keys.key_blocks
    angry = _co(brows["EA angry"]) - _co(brows["Basis"])
    assert angry[:, 1].mean() < -0.01                            # the brows come down in anger


def test_live_apply_moves_face_and_accessories(rigged):
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar

    head = _open(rigged[0])
    live = LiveAvatar(head, DriveSettings(mirror_mix=0.5))
    handles = np.zeros((100, 3), dtype=np.float32)
    handles[40:60, 1] = 0.05                                    # lift the lips
    values = {name: 0.0 for name in EA_KEYS}
    values.update({"EA happy": 0.7, "EA live": 0.5})
    quarter = np.array([np.cos(np.pi / 16), 0, np.sin(np.pi / 16), 0])   # 22.5 degrees about +y
    live.apply(DriveFrame(values, handles, quarter, "happy", True))
    keys = head.data.shape_keys.key_blocks
    assert keys["EA happy"].value == pytest.approx(0.7)
    offset = _co(keys["EA live"]) - _co(keys["Basis"])
    assert np.allclose(offset[live.rig.handle_vertices], handles, atol=1e-5)
    for accessory in live.accessories:
        assert accessory.keys["EA happy"].value == pytest.approx(0.7)
    bpy.context.view_layer.update()     # the turn goes through drivers: Blender's event loop evaluates them
    # the head-turn empty turns (the neck bends, see test_head_turn.py); the object, shoulders' frame, stays
    assert live.control.rotation_quaternion.angle == pytest.approx(np.pi / 8, abs=1e-4)
    assert head.matrix_world == live.rest_matrix
    live.restore()
    assert keys["EA happy"].value == 0 and live.control.rotation_quaternion.angle < 1e-6


def test_bake_writes_a_key_per_frame_on_face_and_accessories(rigged):
    from bpy_extras import anim_utils
    from emotional_avatar.capture import open_source
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar_extension.operators.adapters.bake_writer import bake_video

    head = _open(rigged[0])
    report = bake_video(head, open_source(str(shared(*SMILE))), ExpressionAnalyzer(),
                        DriveSettings(mirror_mix=0.5))
    assert report.frames == 72 and report.faces == 72
    action = head.data.shape_keys.animation_data.action
    if hasattr(action, "fcurves") and bpy.app.version < (5, 0, 0):
        fcurves = action.fcurves
    else:                                                        # Blender 5: layered actions
        slot = head.data.shape_keys.animation_data.action_slot
        fcurves = anim_utils.action_get_channelbag_for_slot(action, slot).fcurves
    happy = fcurves.find('key_blocks["EA happy"].value')
    assert len(happy.keyframe_points) == 72
    values = np.array([k.co[1] for k in happy.keyframe_points])
    assert values[30:45].mean() > 0.4 > values[:8].max()
    mirror = [f for f in fcurves if "EA mirror" in f.data_path]
    assert 1 <= len(mirror) <= 16
    beard = bpy.data.objects["Avatar Head Beard"]
    assert beard.data.shape_keys.animation_data.action is not None
    from emotional_avatar_extension.operators.adapters.head_turn import control_of
    from emotional_avatar_extension.operators.adapters.keyframes import fcurves_of

    control = control_of(head)                                   # head rotation keys: on the head-turn empty
    turns = [np.ptp([k.co[1] for k in f.keyframe_points]) for f in fcurves_of(control)
             if f.data_path == "rotation_quaternion"]
    assert len(turns) == 4 and max(turns) > 0.01                 # the head turns about the neck pivot
    assert not fcurves_of(head)                                  # the object (and the shoulders) stays
    scene = bpy.context.scene                                    # video time mapped onto the scene's rate
    last = happy.keyframe_points[-1].co[0]
    assert last == pytest.approx(1 + 71 / 30 * scene.render.fps / scene.render.fps_base, abs=1e-3)
    assert scene.frame_end == int(np.ceil(last))


def test_edited_mesh_is_reported_and_nothing_is_written(rigged):
    head = _open(rigged[0])
    head.data.vertices[10].co.x += 0.05
    with pytest.raises(RuntimeError, match="edited after Avatar Set-up"):
        bpy.ops.avatar.bake_video(filepath=str(shared(*SMILE)))
    assert head.data.shape_keys.animation_data is None


def test_setup_refuses_a_mesh_without_a_face(ext, empty_scene):
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0)
    sphere = bpy.context.active_object
    keys_before = sphere.data.shape_keys
    with pytest.raises(RuntimeError, match="no face found"):
        bpy.ops.avatar.setup_avatar()
    assert sphere.data.shape_keys is keys_before and "emotional_avatar_rig" not in sphere
    assert len(bpy.data.scenes) == 1                              # the throw-away render scene is gone
