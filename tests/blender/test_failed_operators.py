"""Operators that write data, failed midway: the error is reported and nothing they touched has changed."""

import numpy as np
import pytest
import bpy


def _key_arrays(obj):
    keys = obj.data.shape_keys.key_blocks if obj.data.shape_keys else []
    out = {}
    for key in keys:
        co = np.empty(len(key.data) * 3, dtype=np.float32)
        key.points.foreach_get("co", co)
        out[key.name] = co
    return out


def _same(before, after):
    return before.keys() == after.keys() and all(np.array_equal(before[k], after[k]) for k in before)


@pytest.fixture
def set_up_with_brows(ext, empty_scene):
    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.add_default_accessories(beard=False, moustache=False, topknot=False) == {'FINISHED'}
    head = bpy.data.objects["Avatar Head"]
    return head, next(o for o in head.children if "Eyebrows" in o.name)


def test_setup_with_a_damaged_accessory_binding_changes_nothing(set_up_with_brows):
    """It used to rewrite "EA happy" on the face (max change 0.161) and then fail on the accessory."""
    from emotional_avatar_extension.operators.adapters.accessory_binding import BINDING_PROP

    head, brows = set_up_with_brows
    happy = head.data.shape_keys.key_blocks["EA happy"]
    happy.data[100].co.y += 0.2                           # as a set-up from other displacement sets left it
    brows[BINDING_PROP] = '{"format": 1, "accessory_vertices": "damaged"'
    face_before, brows_before = _key_arrays(head), _key_arrays(brows)
    rig_before = head["emotional_avatar_rig"]
    with pytest.raises(RuntimeError, match="no valid binding"):
        bpy.ops.avatar.setup_avatar()
    assert _same(face_before, _key_arrays(head)) and _same(brows_before, _key_arrays(brows))
    assert head["emotional_avatar_rig"] == rig_before


def test_accessory_keys_with_a_damaged_sibling_write_none(set_up_with_brows):
    """Registering a second accessory writes keys for all accessories: one damaged binding stops all of them."""
    from emotional_avatar_extension.operators.adapters.accessory_binding import BINDING_PROP
    from emotional_avatar_extension.operators.adapters.rig_setup import write_accessory_keys_for
    from emotional_avatar.errors import AvatarError

    head, brows = set_up_with_brows
    good = brows.copy()
    good.data = brows.data.copy()
    bpy.context.scene.collection.objects.link(good)
    good.parent = head
    good_key = good.data.shape_keys.key_blocks["EA happy"]
    good_key.data[0].co.x += 0.5
    good_before = _key_arrays(good)
    brows[BINDING_PROP] = "[]"
    ordered = sorted((good, brows), key=lambda o: o.name)      # whichever comes first, neither is written
    with pytest.raises(AvatarError):
        write_accessory_keys_for(head)
    assert _same(good_before, _key_arrays(good)), [o.name for o in ordered]
