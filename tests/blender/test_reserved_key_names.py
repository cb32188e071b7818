"""Set-up's shape-key names are reserved: a user's own "EA happy" is renamed with a report, never overwritten."""

import numpy as np
import bpy


def _co(key):
    out = np.empty(len(key.data) * 3, dtype=np.float32)
    key.points.foreach_get("co", out)
    return out.reshape(-1, 3)


def _users_key(head, name="EA happy"):
    """A key of the user's own with one of set-up's names: vertex 0 moved 1 unit along x."""
    if head.data.shape_keys is None:
        head.shape_key_add(name="Basis", from_mix=False)
    key = head.shape_key_add(name=name, from_mix=False)
    key.data[0].co.x += 1.0
    key.value = 0.25
    return _co(key).copy()


def test_setup_renames_the_users_key_and_reports_it(ext, empty_scene):
    from emotional_avatar.animation.defaults import expression_library
    from emotional_avatar.templates.avatar import default_handle_vertices
    from emotional_avatar_extension.operators.adapters import rig_setup as rig_ops

    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    head = bpy.context.active_object
    mine = _users_key(head)
    taken = head.shape_key_add(name="EA happy (user)", from_mix=False)      # even the obvious new name is taken
    setup = rig_ops.compute_setup(head, expression_library(), default_handle_vertices())
    messages = rig_ops.write_setup(head, *setup[:4])
    keys = head.data.shape_keys.key_blocks
    assert keys.get("EA happy (user 2)") is not None and keys.get("EA happy (user)") == taken
    assert np.array_equal(_co(keys["EA happy (user 2)"]), mine) and keys["EA happy (user 2)"].value == 0.25
    assert not np.array_equal(_co(keys["EA happy"]), mine)                    # set-up's own key beside it
    assert messages == ["your shape key 'EA happy' was renamed 'EA happy (user 2)': Avatar Set-up owns that name"]
    assert "EA happy" in rig_ops.owned_keys(head) and "EA happy (user 2)" not in rig_ops.owned_keys(head)

    again = rig_ops.write_setup(head, *setup[:4])                               # our own key is rewritten, not renamed
    assert again == [] and keys.get("EA happy (user 3)") is None


def test_the_setup_operator_keeps_the_users_key(ext, empty_scene):
    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    head = bpy.context.active_object
    mine = _users_key(head, "EA live")
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    keys = head.data.shape_keys.key_blocks
    assert np.array_equal(_co(keys["EA live (user)"]), mine)
    assert np.array_equal(_co(keys["EA live"]), _co(keys["Basis"]))           # set-up's live key starts at rest
