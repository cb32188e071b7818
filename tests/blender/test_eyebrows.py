"""Add Default Accessories gives the default avatar eyebrows that carry the face's brow keys."""

import numpy as np
import bpy


def _co(key):
    out = np.empty(len(key.data) * 3, dtype=np.float32)
    key.points.foreach_get("co", out)
    return out.reshape(-1, 3)


def test_add_default_accessories_makes_eyebrows_that_move_with_the_brow_keys(ext, empty_scene):
    from emotional_avatar.accessories.default import brow_landmarks_from_handles
    from emotional_avatar.templates.avatar import default_handle_vertices
    from emotional_avatar_extension.operators.adapters.accessory_binding import accessories_of, follower_for

    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    head = bpy.context.active_object
    assert bpy.ops.avatar.add_default_accessories(beard=False, moustache=False, topknot=False) == {'FINISHED'}
    brows = bpy.data.objects["Avatar Head Eyebrows"]
    mouth = [c for c in head.children if "Teeth" in c.name or "Tongue" in c.name]     # made with the head
    assert sorted(accessories_of(head), key=lambda o: o.name) == sorted([brows, *mouth], key=lambda o: o.name)
    assert len(mouth) == 3 and brows.parent is head
    assert max(brows.active_material.diffuse_color[:3]) < 0.1                # dark, in Workbench too

    face_keys, keys = head.data.shape_keys.key_blocks, brows.data.shape_keys.key_blocks
    assert [k.name for k in keys] == [k.name for k in face_keys]              # a counterpart of every face key
    rest, face_rest = _co(keys["Basis"]), _co(face_keys["Basis"])
    # on the default avatar's FaceMesh brow landmarks (mesh data is the core's frame: +x left, +y up)
    marks = brow_landmarks_from_handles(face_rest, default_handle_vertices(len(face_rest)))
    for sign in (1.0, -1.0):
        brow = rest[np.sign(rest[:, 0]) == sign]
        points = np.array([p for p in marks.values() if np.sign(p[0]) == sign])
        # the hairs lie along the brow ridge: 2.1 mm in from FaceMesh's brow contour and 2.2 mm above it with
        # the handles placed on the mirror-symmetric mesh (issue 14), 3.0 mm in all
        assert np.linalg.norm(brow.mean(axis=0)[:2] - points.mean(axis=0)[:2]) < 0.035
    left = rest[:, 0] > 0

    follower = follower_for(brows)
    for name in ("browDownLeft", "browInnerUp"):                              # the exact counterparts
        expected = follower.shape_key(_co(face_keys[name]) - face_rest)
        assert np.allclose(_co(keys[name]) - rest, expected, atol=1e-5)
    down = _co(keys["browDownLeft"]) - rest
    assert down[left, 1].mean() < -0.02 and np.abs(down[~left]).max() < 0.1 * np.abs(down[left]).max()
    up = _co(keys["browInnerUp"]) - rest
    inner = np.abs(rest[:, 0]) < 0.25
    assert up[inner, 1].mean() > 0.03

    # driven like the face: the evaluated brows move when their key is set
    keys["browInnerUp"].value = 1.0
    mesh = brows.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    moved = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", moved)
    assert np.allclose(moved.reshape(-1, 3) - rest, up, atol=1e-5)
