"""Manual correction of the handles: one empty per handle to move by hand, then re-snap.

Markers live in the collection "EA Handle Markers", parented to the face so they move with it.
Re-snapping takes each marker's position, snaps it to the nearest free vertex and reruns set-up
with those handles (the render-detect-raycast step is skipped).
"""

from __future__ import annotations

import numpy as np
import bpy
from mathutils import Matrix

from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.handles.layout import HANDLE_LANDMARKS
from .rig import read_rig

MARKER_COLLECTION = "EA Handle Markers"
MARKER_PROP = "emotional_avatar_handle"


def _collection(scene) -> bpy.types.Collection:
    collection = bpy.data.collections.get(MARKER_COLLECTION)
    if collection is None:
        collection = bpy.data.collections.new(MARKER_COLLECTION)
    if collection.name not in scene.collection.children:
        scene.collection.children.link(collection)
    return collection


def markers_of(face: bpy.types.Object) -> list[bpy.types.Object]:
    """The handle markers of ``face``, in handle order."""
    found = [o for o in face.children if MARKER_PROP in o]
    return sorted(found, key=lambda o: o[MARKER_PROP])


def show_markers(face: bpy.types.Object, scene) -> list[bpy.types.Object]:
    """Create (or move back) one small empty at each handle vertex of a set-up face."""
    rig = read_rig(face)
    if rig is None:
        raise AvatarError(f"'{face.name}' is not set up: run Avatar Set-up first")
    existing = {o[MARKER_PROP]: o for o in markers_of(face)}
    collection = _collection(scene)
    size = 0.02 * max(face.dimensions) / max(face.scale)
    for k, vertex in enumerate(rig.handle_vertices):
        marker = existing.get(k)
        if marker is None:
            marker = bpy.data.objects.new(f"EA handle {k:03d} (landmark {HANDLE_LANDMARKS[k]})", None)
            marker.empty_display_type = 'SPHERE'
            marker[MARKER_PROP] = k
            marker.parent = face
            marker.matrix_parent_inverse = Matrix.Identity(4)
            collection.objects.link(marker)
        marker.empty_display_size = size
        marker.location = face.data.vertices[int(vertex)].co
    return markers_of(face)


def marker_positions(face: bpy.types.Object) -> np.ndarray:
    """Marker positions in the face's own frame, handle order; every handle must have its marker."""
    markers = markers_of(face)
    if [m[MARKER_PROP] for m in markers] != list(range(len(HANDLE_LANDMARKS))):
        raise AvatarError("handle markers are missing: use Show Handle Markers again")
    to_local = face.matrix_world.inverted()
    return np.array([list(to_local @ m.matrix_world.translation) for m in markers])


def remove_markers(face: bpy.types.Object) -> None:
    for marker in markers_of(face):
        bpy.data.objects.remove(marker)
