"""Set-up caches (bases, followers): keyed by data, bounded, emptied on file load and unregister."""

import bpy


def test_caches_are_keyed_by_data_bounded_and_cleared_on_load(ext, empty_scene, tmp_path):
    from emotional_avatar_extension.operators.adapters import accessory_binding as accessories, caches, rig

    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.add_default_accessories(beard=False, moustache=False, topknot=False) == {'FINISHED'}
    head = bpy.data.objects["Avatar Head"]
    brows = next(o for o in head.children if "Eyebrows" in o.name)
    bound = len(accessories.accessories_of(head))          # the eyebrows, and the teeth and tongue made with the head
    assert bound == 4
    assert len(rig._basis_cache) == 1 and len(accessories._follower_cache) == bound
    _, basis = rig.basis_for(head)
    follower = accessories.follower_for(brows)
    head.data.name, brows.data.name = "renamed head", "renamed brows"       # the same data: the same entries
    assert rig.basis_for(head)[1] is basis and accessories.follower_for(brows) is follower
    assert len(rig._basis_cache) == 1 and len(accessories._follower_cache) == bound

    path = tmp_path / "cached.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))                            # load_post: nothing kept
    assert len(rig._basis_cache) == 0 and len(accessories._follower_cache) == 0

    bounded = caches.DataCache("test", max_entries=3)
    for i in range(10):
        bounded.put(i, object())
    bounded.get(7)                                                          # recently used: kept
    bounded.put(10, object())
    assert len(bounded) == 3 and 7 in bounded and 10 in bounded and 8 not in bounded
    caches.clear_all()
    assert len(bounded) == 0
