"""The head turn bends the neck: a hook to the "EA Head Turn" empty, weighted by a vertex group made at set-up."""

import numpy as np
import pytest
import bpy

from emotional_avatar.animation.driver import DriveFrame, DriveSettings
from emotional_avatar.animation.rig import AvatarRig
from meshdata import evaluated_vertices

YAW = np.radians(30.0)
QUAT = np.array([np.cos(YAW / 2), 0.0, np.sin(YAW / 2), 0.0])     # about the avatar's up (+Y of its mesh)


@pytest.fixture(scope="module")
def rigged(ext):
    """A saved .blend: the default avatar with its beard and eyebrows, set up (made once)."""
    import tempfile

    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.add_default_accessories(beard=True, moustache=False, topknot=False) == {'FINISHED'}
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    path = tempfile.mkdtemp() + "/turn.blend"
    bpy.ops.wm.save_as_mainfile(filepath=path)
    return path


def _open(path):
    bpy.ops.wm.open_mainfile(filepath=path)
    return bpy.data.objects["Avatar Head"]


def _rest(obj) -> np.ndarray:
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)



def _rotated(points, pivot) -> np.ndarray:
    """``points`` turned rigidly by QUAT about ``pivot`` (the mesh frame)."""
    from mathutils import Quaternion

    r = np.array(Quaternion(QUAT).to_matrix())
    return (points - pivot) @ r.T + pivot


def _turned(head):
    from emotional_avatar_extension.operators.adapters.head_turn import control_of

    control = control_of(head)
    control.rotation_quaternion = QUAT
    return control


def test_setup_makes_the_control_group_and_hooks(rigged):
    from emotional_avatar_extension.operators.adapters.head_turn import GROUP, MODIFIER, control_of

    head = _open(rigged)
    control = control_of(head)
    rig = AvatarRig.from_json(head["emotional_avatar_rig"])
    assert control is not None and control.parent is head
    assert np.allclose(control.location, rig.pivot, atol=1e-6)
    for obj in [head, *(c for c in head.children if c.type == 'MESH')]:       # eyes and accessories too
        assert obj.modifiers[0].name == MODIFIER and obj.modifiers[0].object is control, obj.name
        assert GROUP in obj.vertex_groups, obj.name


def test_a_30_degree_yaw_bends_the_neck_and_turns_the_head(rigged):
    from emotional_avatar.avatar.default import boundary_vertices
    from emotional_avatar_extension.operators.adapters.meshes import polymesh_from_mesh

    head = _open(rigged)
    rig = AvatarRig.from_json(head["emotional_avatar_rig"])
    rest = _rest(head)
    _turned(head)
    turned = evaluated_vertices(head)
    head.data.calc_loop_triangles()
    triangles = np.array([list(t.vertices) for t in head.data.loop_triangles])
    rim = boundary_vertices(polymesh_from_mesh(head.data))
    cut = rim[rest[rim, 1] < rest[:, 1].min() + 0.01]                      # the lowest open edge: the neck cut
    assert len(cut) > 20
    assert np.linalg.norm(turned[cut] - rest[cut], axis=1).max() < 0.005   # < 0.5 mm (decimetres)
    top = rest[:, 1] > rest[rig.handle_vertices, 1].max()                   # above the brows
    assert top.sum() > 100
    assert np.abs(turned[top] - _rotated(rest[top], rig.pivot)).max() < 1e-4
    # no triangle inverts: each one's normal stays on the side of its rigidly turned rest normal
    def normals(v):
        return np.cross(v[triangles[:, 1]] - v[triangles[:, 0]], v[triangles[:, 2]] - v[triangles[:, 0]])
    neck = rest[triangles, 1].min(axis=1) < rest[rig.handle_vertices, 1].min()
    before = _rotated(normals(rest)[neck], np.zeros(3))
    after = normals(turned)[neck]
    assert neck.sum() > 50 and (np.einsum("ij,ij->i", before, after) > 0).all()
    eye = bpy.data.objects["Avatar Eye.L"]                                   # the eyes turn with the head:
    local = np.array(eye.matrix_parent_inverse @ eye.matrix_basis)          # their vertices in the face's frame
    in_face = evaluated_vertices(eye) @ local[:3, :3].T + local[:3, 3]
    expected = _rotated(_rest(eye) @ local[:3, :3].T + local[:3, 3], rig.pivot)
    assert np.abs(in_face - expected).max() < 1e-4


def test_a_beard_on_the_neck_bends_with_it(rigged):
    from emotional_avatar.accessories.binding import Binding
    from emotional_avatar_extension.operators.adapters.head_turn import GROUP, group_weights

    head = _open(rigged)
    beard = bpy.data.objects["Avatar Head Beard"]
    binding = Binding.from_json(beard["emotional_avatar_binding"])
    weights = group_weights(beard, GROUP)
    assert 0.0 < weights.min() < 0.9 and weights.max() > 0.95                # it bends: not one rigid piece
    rest_face, rest_beard = _rest(head), _rest(beard)
    _turned(head)
    face, turned = evaluated_vertices(head), evaluated_vertices(beard)
    ld = binding.accessory_vertices
    skin_motion = binding.targets(face) - binding.targets(rest_face)         # where the skin under each LD point went
    beard_motion = turned[ld] - rest_beard[ld]
    assert np.linalg.norm(skin_motion, axis=1).max() > 0.1                   # the turn moved the chin
    assert np.linalg.norm(beard_motion - skin_motion, axis=1).max() < 0.05 * np.linalg.norm(skin_motion, axis=1).max()


def test_a_users_edited_group_survives_another_set_up(rigged):
    from emotional_avatar_extension.operators.adapters.head_turn import GROUP, group_weights

    head = _open(rigged)
    before = group_weights(head, GROUP)
    neck = np.flatnonzero((before > 0.1) & (before < 0.9))
    head.vertex_groups[GROUP].add(neck.tolist(), 0.5, 'REPLACE')           # the user flattens the fade
    beard = bpy.data.objects["Avatar Head Beard"]
    beard_before = group_weights(beard, GROUP)
    bpy.context.view_layer.objects.active = head
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    after = group_weights(head, GROUP)
    assert np.allclose(after[neck], 0.5) and np.allclose(np.delete(after, neck), np.delete(before, neck))
    assert len(head.modifiers) == 1 and sum(c.type == 'EMPTY' for c in head.children) == 1   # nothing doubled
    assert not np.allclose(group_weights(beard, GROUP), beard_before)        # the beard follows the user's group


def test_live_apply_turns_the_control_not_the_object(rigged):
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar
    from emotional_avatar_extension.operators.adapters.head_turn import control_of

    head = _open(rigged)
    control = control_of(head)
    live = LiveAvatar(head, DriveSettings())
    live.apply(DriveFrame({name: 0.0 for name in live.keys}, None, QUAT, "neutral", True))
    assert [d.data_path for d in control.animation_data.drivers] == ["rotation_quaternion"] * 4
    assert head.animation_data is None or not head.animation_data.drivers
    bpy.context.view_layer.update()
    assert control.rotation_quaternion.rotation_difference(tuple(QUAT)).angle < 1e-5
    assert head.matrix_world == live.rest_matrix                             # the shoulders' frame stays
    live.restore()
    assert control.rotation_quaternion.angle < 1e-6 and control.animation_data is None   # drivers gone


def test_a_face_set_up_before_the_control_still_turns_as_an_object(rigged):
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar
    from emotional_avatar_extension.operators.adapters.head_turn import MODIFIER, control_of

    head = _open(rigged)
    bpy.data.objects.remove(control_of(head))                                # as an older .blend has it
    for obj in [head, *head.children]:
        obj.modifiers.remove(obj.modifiers[MODIFIER])
    live = LiveAvatar(head, DriveSettings())
    assert live.control is None
    live.apply(DriveFrame({name: 0.0 for name in live.keys}, None, QUAT, "neutral", True))
    bpy.context.view_layer.update()
    turned = (live.rest_matrix.inverted() @ head.matrix_world).to_quaternion()
    assert turned.angle == pytest.approx(YAW, abs=1e-4)
    live.restore()
    assert head.matrix_world == live.rest_matrix


def test_an_accessory_added_after_set_up_gets_its_hook_when_the_head_next_turns(rigged):
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar
    from emotional_avatar_extension.operators.adapters.head_turn import GROUP, MODIFIER, control_of, group_weights

    head = _open(rigged)
    bpy.context.view_layer.objects.active = head
    assert bpy.ops.avatar.add_default_accessories(moustache=True, topknot=False, eyebrows=False) == {'FINISHED'}
    moustache = bpy.data.objects["Avatar Head Moustache"]
    assert moustache.modifiers.get(MODIFIER) is None
    LiveAvatar(head, DriveSettings())                                         # live mode or a bake starts
    assert moustache.modifiers[0].name == MODIFIER and moustache.modifiers[0].object is control_of(head)
    assert np.allclose(group_weights(moustache, GROUP), 1.0)                  # on the upper lip: the head
