"""Put the default avatar (head, eyes, ARKit face-unit shape keys, materials) into a scene."""

from __future__ import annotations

import json
import math

import bpy
import numpy as np
from mathutils import Matrix

from ...emotional_avatar.avatar import load_default_avatar
from ...emotional_avatar.avatar.eyes import uv_sphere
from .materials import make_eye_material, make_lip_material, make_mouth_material, make_skin_material
from .meshes import add_shape_keys, mesh_from_polymesh
from .mouth_parts import add_mouth_parts

AVATAR_PROP = "emotional_avatar"           # JSON on the head object: what it is, for later set-up
HEAD_NAME = "Avatar Head"

# The core works in the MakeHuman frame (decimetres, +Y up, face along +Z). The object
# transform turns that into Blender's (metres, +Z up, face along -Y) so mesh data == core arrays.
CORE_TO_BLENDER = Matrix.Rotation(math.pi / 2, 4, 'X') @ Matrix.Scale(0.1, 4)


def default_avatar_matrix(avatar) -> Matrix:
    """The head's world matrix: where MakeHuman puts the head, with the object's origin at its neck pivot."""
    return CORE_TO_BLENDER @ Matrix.Translation(avatar.origin_in_base.tolist())


def _give_the_mouth_its_material(mesh: bpy.types.Mesh, polygons) -> None:
    """The mouth's inside (polygons behind the lips) takes the second material slot: dark, as a real mouth."""
    mesh.materials.append(make_mouth_material())
    index = np.zeros(len(mesh.polygons), dtype=np.int32)
    index[polygons] = 1
    mesh.polygons.foreach_set("material_index", index)


def _give_the_lips_their_material(mesh: bpy.types.Mesh, mouth_polygons) -> None:
    """The lips take the third slot: the skin shader in lip tones, and a lip colour in the solid viewport
    (where, with one skin colour, the mouth could only be told apart by its shading)."""
    from ...emotional_avatar.avatar.mouth import lip_polygons
    from .meshes import polymesh_from_mesh

    mesh.materials.append(make_lip_material())
    index = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("material_index", index)
    index[lip_polygons(polymesh_from_mesh(mesh), mouth_polygons)] = len(mesh.materials) - 1
    mesh.polygons.foreach_set("material_index", index)


IRIS_COS = 0.91                        # polygons within ~24 degrees of the gaze: iris and pupil (as the shader's ramp)


def _give_the_iris_its_material(mesh: bpy.types.Mesh, eye_material: bpy.types.Material) -> None:
    """The iris and pupil take a second slot: the same shader (renders do not change), a dark viewport colour.

    The eye shader draws the iris from the UV map, which the solid viewport (where people watch live mode)
    never shows: there the eyes were blank white discs. Polygons, like UVs, ride on the mesh: the slot's
    iris follows the head turn and the gaze keys too.
    """
    iris = eye_material.copy()
    iris.name = "Avatar Iris"
    iris.diffuse_color = (0.12, 0.07, 0.035, 1.0)
    mesh.materials.append(iris)
    centres = np.empty(len(mesh.polygons) * 3, dtype=np.float32)
    mesh.polygons.foreach_get("center", centres)
    centres = centres.reshape(-1, 3)
    cosine = centres[:, 2] / np.linalg.norm(centres, axis=1)         # the gaze is the sphere's +Z pole
    mesh.polygons.foreach_set("material_index", (cosine > IRIS_COS).astype(np.int32))


def _add_blink_keys(head: bpy.types.Object, avatar) -> None:
    """"EA blink L" / "EA blink R" on the face: at 1 that eye's lids are closed over the eyeball, skin over
    all of it (the ARKit eyeBlink unit, its lid skin held outside the eyeball: ``avatar/lids.py``).

    Avatar Set-up leaves them as they are (they are not among the keys it owns); live mode and bakes set
    their values, 0..1, per frame. Accessories get their counterparts at set-up (eyelashes close with the lids).
    """
    from ...emotional_avatar.animation.patterns import BLINK_KEYS
    from ...emotional_avatar.avatar.lids import blink_offsets

    add_shape_keys(head, {BLINK_KEYS[side]: blink_offsets(avatar, side) for side in ("left", "right")})


def _add_gaze_keys(eye: bpy.types.Object) -> None:
    """The four "EA gaze ..." keys on the eyeball mesh: at 1 the sphere is turned GAZE_KEY_DEGREES about its
    centre (the eye object's origin) towards the avatar's own left (+x), right, up (+y) or down.

    The eyes share one mesh, so both eyes look the same way. The head turn's hook acts after the keys.
    """
    from ...emotional_avatar.animation.patterns import GAZE_KEY_DEGREES, GAZE_KEYS
    from ...emotional_avatar.avatar.eyes import gaze_offsets

    rest = np.empty(len(eye.data.vertices) * 3, dtype=np.float64)
    eye.data.vertices.foreach_get("co", rest)
    every = np.arange(len(eye.data.vertices))
    add_shape_keys(eye, {GAZE_KEYS[name]: (every, offsets)
                         for name, offsets in gaze_offsets(rest.reshape(-1, 3), GAZE_KEY_DEGREES).items()})


def add_default_avatar(collection: bpy.types.Collection) -> bpy.types.Object:
    """Create the default avatar in ``collection``; returns the head object (eyes are its children)."""
    avatar = load_default_avatar()
    head = bpy.data.objects.new(HEAD_NAME, mesh_from_polymesh(HEAD_NAME, avatar.head))
    head.matrix_world = default_avatar_matrix(avatar)
    head.data.materials.append(make_skin_material())
    _give_the_mouth_its_material(head.data, avatar.mouth_polygons)
    _give_the_lips_their_material(head.data, avatar.mouth_polygons)
    collection.objects.link(head)
    add_shape_keys(head, avatar.face_units)
    _add_blink_keys(head, avatar)
    head[AVATAR_PROP] = json.dumps({"kind": "default_avatar", "format": 1,
                                    "vertex_count": avatar.head.n_vertices})

    eye_material = make_eye_material()
    eye_mesh = mesh_from_polymesh("Avatar Eye", uv_sphere(avatar.eye_radius))
    eye_mesh.materials.append(eye_material)
    _give_the_iris_its_material(eye_mesh, eye_material)
    for side, centre in zip(("L", "R"), avatar.eye_centres):
        eye = bpy.data.objects.new(f"Avatar Eye.{side}", eye_mesh)
        eye.parent = head
        eye.matrix_parent_inverse = Matrix.Identity(4)
        eye.location = centre
        collection.objects.link(eye)
    _add_gaze_keys(eye)                         # either eye: the keys live on the mesh they share
    add_mouth_parts(head, avatar)
    return head
