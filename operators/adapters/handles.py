"""Automatic handle placement on any head mesh: render the face, detect landmarks, cast them back."""

from __future__ import annotations

import numpy as np
import bpy
from mathutils import Vector

from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.geometry.rays import nearest_hits
from ...emotional_avatar.handles import HandlePlacement, place_handles
from .face_render import render_rest_shape
from .meshes import polymesh_from_mesh

FACE_MARGIN = 1.8          # second render frames the face's height times this


def _detect(rgb: np.ndarray, obj_name: str) -> np.ndarray:
    from ...emotional_avatar.landmarks import FaceTracker

    result = FaceTracker().process_image(rgb)
    if not result.face_found:
        raise AvatarError(f"no face found on a front view of '{obj_name}': its face must look towards -Y "
                          "(Blender's front view, numpad 1) and be a human-like face")
    return result.landmarks


def _triangles(obj: bpy.types.Object) -> tuple[np.ndarray, np.ndarray]:
    mesh = polymesh_from_mesh(obj.data)
    return mesh.vertices, mesh.triangulate()[0]


def _rest_bounds(obj: bpy.types.Object) -> tuple[Vector, Vector]:
    """World bounds of ``obj``'s rest shape, the one rendered: its modifiers (the head-turn hook, whose
    identity at rest is only exact to float precision) and shape keys must not move the framing."""
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    lo, hi = co.min(axis=0).tolist(), co.max(axis=0).tolist()
    corners = [obj.matrix_world @ Vector((x, y, z))
               for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    return (Vector(tuple(min(c[i] for c in corners) for i in range(3))),
            Vector(tuple(max(c[i] for c in corners) for i in range(3))))


def find_face(obj: bpy.types.Object) -> tuple[np.ndarray, object]:
    """Landmarks (468x3 px) on a face-framed render of ``obj`` and that render's camera (obj frame)."""
    low, high = _rest_bounds(obj)
    first, camera = render_rest_shape(obj, (low + high) / 2, max(high.z - low.z, high.x - low.x))
    landmarks = _detect(first, obj.name)
    # zoom on the face: its centre on the surface and its height, from the first view
    vertices, triangles = _triangles(obj)
    origin, direction = camera.rays(landmarks[:, :2].mean(axis=0, keepdims=True))
    tri, dist, _ = nearest_hits(origin, direction, vertices, triangles)
    if tri[0] < 0:
        raise AvatarError(f"the face found on '{obj.name}' does not lie on its mesh")
    centre = obj.matrix_world @ Vector(origin[0] + dist[0] * direction[0])
    span_px = np.ptp(landmarks[:, 1])
    frame_height = max(high.z - low.z, high.x - low.x)
    face_height = span_px / camera.height * frame_height * 1.1
    second, camera = render_rest_shape(obj, centre, FACE_MARGIN * face_height)
    return _detect(second, obj.name), camera


def place_avatar_handles(obj: bpy.types.Object) -> HandlePlacement:
    """The 100 handle vertices of ``obj`` found by render-detect-raycast."""
    landmarks, camera = find_face(obj)
    vertices, triangles = _triangles(obj)
    return place_handles(landmarks, camera, vertices, triangles)
