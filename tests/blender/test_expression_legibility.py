"""The avatar's expression keys read as their expressions (issue 14), judged by the project's network.

What a user gets: Add Default Avatar, Avatar Set-up, Add Default Accessories (topknot, eyebrows), then each
"EA ..." key at 1.0 alone, the head turned -15, 0 and +15 degrees as live mode turns it. Workbench renders
(0.5 s each; bench/expression_legibility.py adds Cycles, half weights and close-ups). Each render goes
through the camera-frame pipeline (FaceTracker, then the person-independent ``AppearanceModel``), so a key
that tears the mouth or hides under an accessory fails here.
"""

import math

import numpy as np
import pytest
import bpy

from emotional_avatar.expression import CLASSES

YAWS = (-15.0, 0.0, 15.0)
SIZE = 512


@pytest.fixture(scope="module")
def avatar(ext, tmp_path_factory):
    from emotional_avatar.cli.blender_layer import import_blender_module

    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    face = bpy.context.view_layer.objects.active
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.add_default_accessories() == {'FINISHED'}
    names = " ".join(c.name for c in face.children)
    assert "Topknot" in names and "Eyebrows" in names and "Beard" not in names     # the defaults
    preview = import_blender_module("operators.adapters.preview")
    preview.add_camera_and_lights(bpy.context.scene, face)
    preview.configure_render(bpy.context.scene, "workbench", (SIZE, SIZE))
    return face, tmp_path_factory.mktemp("legibility")


def _render_class(face, folder, name, yaw):
    import cv2
    from emotional_avatar.appearance.model import AppearanceModel
    from emotional_avatar.landmarks import FaceTracker

    for obj in (face, *face.children):
        if obj.type != 'MESH' or obj.data.shape_keys is None:      # the head turn's empty has no data
            continue
        for key in obj.data.shape_keys.key_blocks[1:]:
            if key.name.startswith("EA "):
                key.value = 1.0 if key.name == f"EA {name}" else 0.0
    face.rotation_mode = 'XYZ'
    face.rotation_euler[2] = math.radians(yaw)
    path = folder / f"{name}_{yaw:+.0f}.png"
    bpy.context.scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    rgb = cv2.imread(str(path))[:, :, ::-1].copy()
    found = FaceTracker().process_image(rgb)
    assert found.face_found, f"no face found on the {name} render at yaw {yaw}"
    return CLASSES[int(np.argmax(AppearanceModel().read(rgb, found.landmarks).probabilities))]


@pytest.mark.parametrize("name", ["neutral", "happy", "angry", "surprised", "sad"])
def test_each_key_reads_as_its_expression_at_every_turn(avatar, name):
    face, folder = avatar
    read = [_render_class(face, folder, name, yaw) for yaw in YAWS]
    face.rotation_euler[2] = 0.0
    assert read == [name] * len(YAWS), f"EA {name} at yaws {YAWS} read as {read}"
