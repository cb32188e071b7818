"""The default avatar's eyes: the iris drawn in Cycles whatever the head turn, lids that close, gaze keys that
turn the eyeball, and keys that Avatar Set-up leaves alone. Small Cycles renders (256x128) through the camera
bench/eye_visibility.py uses; ``operators/eye_check.py`` counts the pixels."""

import math
import tempfile

import numpy as np
import pytest
import bpy

from emotional_avatar.animation.patterns import BLINK_KEYS, GAZE_KEY_DEGREES, GAZE_KEYS

SIZE = (256, 128)


@pytest.fixture(scope="module")
def saved(ext):
    """A saved .blend: the default avatar with its accessories, set up, lit, a camera on the eyes (made once)."""
    from mathutils import Vector
    from emotional_avatar_extension.operators.jobs import default_scene
    from emotional_avatar_extension.operators.adapters.preview import add_camera_and_lights, configure_render

    head = default_scene(accessories=True)
    scene = bpy.context.scene
    camera = add_camera_and_lights(scene, head)
    configure_render(scene, "cycles", SIZE, 8)
    bpy.context.view_layer.update()
    eyes = [bpy.data.objects["Avatar Eye.L"], bpy.data.objects["Avatar Eye.R"]]
    camera.location = sum((e.matrix_world.translation for e in eyes), Vector()) / 2 + Vector((0.0, -0.35, 0.0))
    camera.data.sensor_fit = 'HORIZONTAL'
    path = tempfile.mkdtemp() + "/eyes.blend"
    bpy.ops.wm.save_as_mainfile(filepath=path)
    return path


def _open(path, yaw=0.0, **values):
    """The saved avatar, its head turned ``yaw`` degrees (the head-turn empty) and keys set (name_with_underscores)."""
    from emotional_avatar_extension.operators.adapters.head_turn import control_of

    bpy.ops.wm.open_mainfile(filepath=path)
    head = bpy.data.objects["Avatar Head"]
    half = math.radians(yaw) / 2
    control_of(head).rotation_quaternion = (math.cos(half), 0.0, math.sin(half), 0.0)
    keys = {**dict(head.data.shape_keys.key_blocks.items()),
            **dict(bpy.data.objects["Avatar Eye.L"].data.shape_keys.key_blocks.items())}
    for name, value in values.items():
        keys[name.replace("_", " ")].value = value
    bpy.context.view_layer.update()
    return head


def _beauty(scene) -> np.ndarray:
    import cv2

    path = tempfile.mkdtemp() + "/beauty.png"
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    return cv2.cvtColor(cv2.imread(path), cv2.COLOR_BGR2RGB)


def _counts(head, beauty=None):
    from emotional_avatar_extension.operators.adapters.eye_check import count_eye_pixels

    return {c.name[-1]: c for c in count_eye_pixels(bpy.context.scene, head, beauty)}


def test_the_iris_shows_after_a_head_turn_in_cycles(saved):
    """Turned 10 degrees (where the object-coordinate shader drew blank white eyeballs: 0-5% of the iris's
    pixels dark), both irises are drawn: most pixels where the mesh's iris is seen are darker than the sclera."""
    head = _open(saved, yaw=10.0)
    counts = _counts(head, _beauty(bpy.context.scene))
    for eye in counts.values():
        assert eye.is_open and eye.iris_dark > 0.4 and eye.iris_drawn, eye


def test_a_blink_at_1_hides_that_eyes_sclera(saved):
    head = _open(saved, yaw=10.0, **{BLINK_KEYS["left"].replace(" ", "_"): 1.0})
    counts = _counts(head)
    assert counts["L"].iris == 0 and counts["L"].sclera == 0 and counts["L"].disc > 1000    # the avatar's left eye
    assert counts["R"].is_open                                                              # the other one stays open


def test_the_gaze_keys_move_the_iris_the_right_way_in_cycles(saved):
    """Left is the avatar's own left: the camera faces it, so the iris moves right in the picture; up moves up."""
    rest = _counts(_open(saved))
    left = _counts(_open(saved, **{GAZE_KEYS["left"].replace(" ", "_"): 1.0}))
    up = _counts(_open(saved, **{GAZE_KEYS["up"].replace(" ", "_"): 1.0}))
    for side in "LR":
        assert left[side].iris_offset[0] - rest[side].iris_offset[0] > 0.15
        assert abs(left[side].iris_offset[1] - rest[side].iris_offset[1]) < 0.05
        assert up[side].iris_offset[1] - rest[side].iris_offset[1] > 0.1


def _evaluated(obj) -> np.ndarray:
    mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def test_the_hook_turns_the_gazing_eye_with_the_head_and_the_solid_views_iris_follows(saved):
    """Turned 30 degrees and looking left, the eye's vertices are the gaze key's, turned rigidly about the
    neck; the iris slot (the solid viewport's iris) sits around the turned pole."""
    from mathutils import Quaternion
    from emotional_avatar.animation.rig import AvatarRig

    head = _open(saved, yaw=30.0, **{GAZE_KEYS["left"].replace(" ", "_"): 1.0})
    eye = bpy.data.objects["Avatar Eye.L"]
    rig = AvatarRig.from_json(head["emotional_avatar_rig"])
    keyed = np.array([list(p.co) for p in eye.data.shape_keys.key_blocks[GAZE_KEYS["left"]].data])
    local = np.array(eye.matrix_parent_inverse @ eye.matrix_basis)               # eye -> face frame
    turn = np.array(Quaternion((math.cos(math.radians(15)), 0, math.sin(math.radians(15)), 0)).to_matrix())
    expected = (keyed @ local[:3, :3].T + local[:3, 3] - rig.pivot) @ turn.T + rig.pivot
    assert np.abs(_evaluated(eye) @ local[:3, :3].T + local[:3, 3] - expected).max() < 1e-4
    index = np.array([p.material_index for p in eye.data.polygons])
    corners = [list(p.vertices) for p in eye.data.polygons]
    iris_centre = np.mean([keyed[c].mean(axis=0) for c, i in zip(corners, index) if i == 1], axis=0)
    angle = math.degrees(math.atan2(iris_centre[0], iris_centre[2]))             # towards +x, the avatar's left
    assert angle == pytest.approx(GAZE_KEY_DEGREES, abs=1.0)


def test_the_eye_keys_survive_avatar_set_up_twice(saved):
    from emotional_avatar_extension.operators.adapters.rig_setup import owned_keys

    head = _open(saved)
    keys = head.data.shape_keys.key_blocks

    def coordinates(name):
        out = np.empty(len(keys[name].data) * 3, dtype=np.float32)
        keys[name].points.foreach_get("co", out)
        return out

    before = {name: coordinates(name) for name in BLINK_KEYS.values()}
    bpy.context.view_layer.objects.active = head
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}                          # the second set-up
    assert not [k.name for k in keys if "(user" in k.name]                         # nothing renamed
    for name, co in before.items():
        assert np.array_equal(coordinates(name), co) and name not in owned_keys(head)
    assert set(GAZE_KEYS.values()) <= set(bpy.data.objects["Avatar Eye.R"].data.shape_keys.key_blocks.keys())
    lashes = [c for c in head.children if c.type == 'MESH' and c.data.shape_keys
              and "eyeBlinkLeft" in c.data.shape_keys.key_blocks]
    assert lashes                                             # the eyebrows and the topknot follow the face
    for accessory in lashes:                                  # and get the blinks' counterparts
        assert set(BLINK_KEYS.values()) <= set(accessory.data.shape_keys.key_blocks.keys()), accessory.name
