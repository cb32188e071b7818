"""The Add Default Avatar operator on real Blender data."""

import numpy as np
import bpy
import mathutils

from emotional_avatar.avatar import load_default_avatar


def _snapshot():
    return (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials))


def test_add_default_avatar_builds_head_eyes_and_shape_keys(ext, empty_scene):
    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    head = bpy.data.objects["Avatar Head"]
    avatar = load_default_avatar()
    co = np.empty(len(head.data.vertices) * 3, dtype=np.float32)
    head.data.vertices.foreach_get("co", co)
    assert np.allclose(co.reshape(-1, 3), avatar.head.vertices, atol=1e-5)   # mesh data == core arrays
    keys = head.data.shape_keys.key_blocks
    assert len(keys) == 55 and keys[0].name == "Basis"                      # 52 face units and the 2 blinks
    jaw = np.empty(len(co), dtype=np.float32)
    keys["jawOpen"].data.foreach_get("co", jaw)
    assert np.allclose(jaw.reshape(-1, 3) - co.reshape(-1, 3), avatar.face_unit_dense("jawOpen"), atol=1e-5)
    children = [o for o in bpy.data.objects if o.parent is head]
    eyes = [o for o in children if "Eye" in o.name]
    assert sorted(o.name for o in children if o not in eyes) == [          # and the teeth and tongue
        "Avatar Head Lower Teeth", "Avatar Head Tongue", "Avatar Head Upper Teeth"]
    assert sorted(o.name for o in eyes) == ["Avatar Eye.L", "Avatar Eye.R"]
    # Blender's frame: Z up, face towards -Y, real size (a head is ~25-30 cm tall)
    z = [(head.matrix_world @ v.co).z for v in head.data.vertices]
    assert 0.2 < max(z) - min(z) < 0.35
    nose = max(head.data.vertices, key=lambda v: v.co.z)
    assert (head.matrix_world @ nose.co).y < -0.1
    assert head.active_material.name.startswith("Avatar Skin")


def test_the_eyes_show_an_iris_in_the_solid_viewport(ext, empty_scene):
    """The solid viewport shows material colours only: the iris needs its own slot, facing the front."""
    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    eye = bpy.data.objects["Avatar Eye.L"]
    sclera, iris = eye.data.materials
    assert max(sclera.diffuse_color[:3]) > 0.8 and max(iris.diffuse_color[:3]) < 0.2
    assert iris.node_tree is not sclera.node_tree and len(iris.node_tree.nodes) == len(sclera.node_tree.nodes)
    gaze = eye.matrix_world.to_3x3() @ mathutils.Vector((0, 0, 1))        # the sphere's +Z pole, in the world
    assert gaze.normalized().y < -0.9                                    # looks out of the face (-Y)
    index = np.array([p.material_index for p in eye.data.polygons])
    front = np.array([p.center.z / p.center.length for p in eye.data.polygons])
    assert 30 <= index.sum() <= 60 and front[index == 1].min() > 0.9 and front[index == 0].max() < 0.95


def test_missing_avatar_file_is_reported_and_changes_nothing(ext, empty_scene, tmp_path, monkeypatch):
    monkeypatch.setenv("EMOTIONAL_AVATAR_DATA", str(tmp_path))
    before = _snapshot()
    try:
        bpy.ops.avatar.add_default_avatar()
    except RuntimeError as exc:          # bpy turns an ERROR report into RuntimeError when run from Python
        assert "run set-up first" in str(exc)
    else:
        raise AssertionError("the operator should have reported an error")
    assert _snapshot() == before


def test_the_open_mouth_is_dark_inside(ext, empty_scene):
    """The mouth bag has its own dark material: an open mouth renders as a cavity, not as lit skin."""
    from emotional_avatar.cli.blender_layer import import_blender_module

    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    head = bpy.data.objects["Avatar Head"]
    index = np.empty(len(head.data.polygons), dtype=np.int32)
    head.data.polygons.foreach_get("material_index", index)
    assert np.array_equal(np.flatnonzero(index == 1), np.sort(load_default_avatar().mouth_polygons))
    assert head.data.materials[1].name.startswith("Avatar Mouth") and max(head.data.materials[1].diffuse_color[:3]) < 0.2

    studio = import_blender_module("operators.adapters.expression_render").ExpressionStudio("workbench", 256)
    try:
        studio.set_units({"jawOpen": 0.6})
        for part in studio.head.children:          # the teeth and tongue fill the opening: measure the bag behind
            if "Teeth" in part.name or "Tongue" in part.name:
                part.hide_render = True
        dark = studio.render().mean(axis=2)
        mouth = next(m for m in studio.head.data.materials if m.name.startswith("Avatar Mouth"))
        mouth.diffuse_color = studio.skin_materials[0].diffuse_color       # as before: the skin's colour
        lit = studio.render().mean(axis=2)
    finally:
        studio.close()
    inside = np.abs(dark - lit) > 10                                   # the mouth's inside, as the camera sees it
    assert inside.sum() > 100
    assert np.median(dark[inside]) < 0.5 * np.median(lit[inside])
    assert np.median(dark[inside]) > 0.1 * np.median(lit[inside])      # dark, but a mouth, not a void


def test_the_lips_read_in_the_solid_viewport(ext, empty_scene):
    """The lips have a slot of their own: a lip colour in the solid view, where materials show only that."""
    from pathlib import Path

    import cv2

    from emotional_avatar.cli.blender_layer import import_blender_module

    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    head = bpy.data.objects["Avatar Head"]
    skin, mouth, lips = head.data.materials
    assert lips.name.startswith("Avatar Lips") and lips.use_nodes                  # the skin shader, lip tones
    red = lambda c: c[0] - (c[1] + c[2]) / 2                                       # noqa: E731
    assert red(lips.diffuse_color) > red(skin.diffuse_color) + 0.1
    index = np.empty(len(head.data.polygons), dtype=np.int32)
    head.data.polygons.foreach_get("material_index", index)
    centres = np.empty(len(index) * 3, dtype=np.float32)
    head.data.polygons.foreach_get("center", centres)
    centres = centres.reshape(-1, 3)
    on_lips = centres[index == 2]
    assert 60 < len(on_lips) < 400                                                 # a band, not the chin
    mouth_centre = centres[index == 1].mean(axis=0)
    assert np.abs(on_lips - mouth_centre).max(axis=0)[1] < 0.4                    # within 4 cm up and down
    assert np.ptp(on_lips[:, 0]) > 0.35                                            # corner to corner
    preview = import_blender_module("operators.adapters.preview")
    scene = bpy.context.scene
    preview.add_camera_and_lights(scene, head)
    preview.configure_render(scene, "workbench", (256, 256), 1)
    scene.display.shading.color_type = 'MATERIAL'                                  # as the solid viewport
    path = str(Path(bpy.app.tempdir or "/tmp") / "ea_lips_test.png")
    preview.render_png(scene, path)
    image = cv2.cvtColor(cv2.imread(path), cv2.COLOR_BGR2RGB).astype(float)
    redness = image[..., 0] - (image[..., 1] + image[..., 2]) / 2
    face = redness[64:192, 64:192]
    assert np.percentile(face, 99.5) > np.median(face) + 15                        # the lips stand out
