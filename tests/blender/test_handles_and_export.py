"""Manual handle correction, custom displacement sets, and glTF export of the expression keys."""

import json

import numpy as np
import pytest
import bpy

from emotional_avatar.animation.rig import AvatarRig


@pytest.fixture
def set_up_head(ext, empty_scene):
    bpy.ops.avatar.add_default_avatar()
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    return bpy.context.active_object


def test_moved_marker_re_snaps_its_handle(set_up_head):
    head = set_up_head
    before = AvatarRig.from_json(head["emotional_avatar_rig"])
    assert bpy.ops.avatar.show_handle_markers() == {'FINISHED'}
    markers = [o for o in head.children if "emotional_avatar_handle" in o]
    assert len(markers) == 100
    target = 4000                                                   # move handle 0 onto another vertex
    markers[0].location = head.data.vertices[target].co
    bpy.context.view_layer.objects.active = head
    assert bpy.ops.avatar.resnap_handles() == {'FINISHED'}
    after = AvatarRig.from_json(head["emotional_avatar_rig"])
    assert after.handle_vertices[0] == target
    assert np.array_equal(after.handle_vertices[1:], before.handle_vertices[1:])
    assert not [o for o in head.children if "emotional_avatar_handle" in o]


def test_set_up_with_recorded_sets(ext, empty_scene, tmp_path):
    from emotional_avatar.animation.defaults import load_default_sets
    from emotional_avatar.animation.displacements import DisplacementSet, save_sets

    sets, _ = load_default_sets()
    doubled = DisplacementSet("happy", sets["happy"].neutral, 2 * sets["happy"].frames, "test: twice the default")
    path = tmp_path / "mine.json"
    save_sets(path, {"happy": doubled})
    bpy.ops.avatar.add_default_avatar()
    head = bpy.context.active_object
    keys = lambda: head.data.shape_keys.key_blocks                 # noqa: E731
    offset = lambda k: np.array([v.co[:] for v in keys()[k].data]) - np.array([v.co[:] for v in keys()["Basis"].data])  # noqa: E731,E501
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    default_happy, default_sad = offset("EA happy"), offset("EA sad")
    assert bpy.ops.avatar.setup_avatar(displacement_sets=str(path)) == {'FINISHED'}
    assert np.allclose(offset("EA happy"), 2 * default_happy, atol=1e-4)      # the recorded set is used ...
    assert np.allclose(offset("EA sad"), default_sad, atol=1e-6)              # ... the defaults fill the rest
    assert head["emotional_avatar_sets"] == str(path)


def test_gltf_export_keeps_the_expression_keys(set_up_head, tmp_path):
    path = tmp_path / "avatar.gltf"
    bpy.ops.object.select_all(action='DESELECT')
    set_up_head.select_set(True)
    bpy.ops.export_scene.gltf(filepath=str(path), export_format='GLTF_SEPARATE', use_selection=True,
                              export_morph=True)
    doc = json.loads(path.read_text())
    names = [n for m in doc["meshes"] for n in m.get("extras", {}).get("targetNames", [])]
    assert {"EA happy", "EA angry", "EA surprised", "EA sad", "jawOpen"} <= set(names)
