"""A second, different UV layout for the default head, and the face region, for the template tests."""

from __future__ import annotations

import numpy as np


def cylindrical_uvs(vertices: np.ndarray, corner_verts: np.ndarray, loop_starts: np.ndarray,
                    loop_totals: np.ndarray) -> np.ndarray:
    """Per-corner UVs (n_corners, 2) of a cylindrical projection about the head's vertical axis.

    The face (+Z) lands upright in the middle (u = 0.5); the seam runs down the back of the head, where
    polygons that straddle it get their corners on one side (so the seam vertices have two UVs).
    """
    centre = vertices.mean(axis=0)
    angle = np.arctan2(vertices[:, 0] - centre[0], vertices[:, 2] - centre[2])
    u = 0.5 + angle / (2 * np.pi)
    y = vertices[:, 1]
    v = 0.05 + 0.9 * (y - y.min()) / np.ptp(y)
    uv = np.stack([u, v], axis=1)[corner_verts]
    poly = np.repeat(np.arange(len(loop_totals)), loop_totals)
    span = np.maximum.reduceat(uv[:, 0], loop_starts) - np.minimum.reduceat(uv[:, 0], loop_starts)
    wrap = (span[poly] > 0.5) & (uv[:, 0] < 0.5)
    uv[wrap, 0] += 1.0
    return uv


def cylindrical_copy(mesh):
    """The same head with the cylindrical UV layout: a "different mesh" for templates."""
    from emotional_avatar.mesh import PolyMesh

    return PolyMesh(mesh.vertices.copy(), mesh.loop_starts, mesh.loop_totals, mesh.corner_verts,
                    cylindrical_uvs(mesh.vertices, mesh.corner_verts, mesh.loop_starts, mesh.loop_totals))


def reshaped_copy(mesh):
    """A differently proportioned head: wider at the brow than at the jaw, shallower, cylindrically unwrapped."""
    from emotional_avatar.mesh import PolyMesh

    v = mesh.vertices.copy()
    t = (v[:, 1] - v[:, 1].min()) / np.ptp(v[:, 1])
    v[:, 0] *= 0.95 + 0.3 * t                           # non-affine: widens towards the top
    v[:, 2] *= 0.85
    v[:, 1] *= 1.1
    return PolyMesh(v, mesh.loop_starts, mesh.loop_totals, mesh.corner_verts,
                    cylindrical_uvs(v, mesh.corner_verts, mesh.loop_starts, mesh.loop_totals))


def face_vertices(mesh, handle_vertices, radius: float = 0.05, hidden: float = 0.04) -> np.ndarray:
    """Vertices inside the face oval (frontal projection of the handles' hull) that a front view sees:
    none of their neighbours in the front view lies more than ``hidden`` in front (eye sockets are out)."""
    from scipy.spatial import Delaunay, cKDTree

    v = mesh.vertices
    handles = v[handle_vertices]
    inside = Delaunay(handles[:, :2]).find_simplex(v[:, :2]) >= 0
    front = v[:, 2] > np.percentile(handles[:, 2], 5)
    candidates = np.flatnonzero(inside & front)
    tree = cKDTree(v[candidates, :2])
    nearby = tree.query_ball_point(v[candidates, :2], radius)
    visible = np.array([v[candidates[n], 2].max() - v[i, 2] < hidden for i, n in zip(candidates, nearby)])
    return candidates[visible]


def vertex_uvs(mesh, vertices, island_handles) -> np.ndarray:
    """(k, 2) UV of each vertex on the face island (NaN when a vertex is not on it)."""
    island_of_corner = np.repeat(island_handles.islands, mesh.loop_totals)
    uv = np.full((mesh.n_vertices, 2), np.nan)
    on = island_of_corner == island_handles.island
    uv[mesh.corner_verts[on]] = mesh.corner_uvs[on]
    return uv[vertices]


def handles_off_the_face_island(mesh, handle_vertices, landmarks=(159, 374)) -> np.ndarray:
    """The handles with ``landmarks`` moved onto the nearest vertex that no polygon of the face island uses.

    What a ray through a lid's margin does when the eyeballs are separate objects: it ends at the back of
    the eye socket, another UV island (the default head's handles did so before they were refined onto the
    eye opening's rim; a user's own mesh and its raycast handles can still). The seam handling is tested
    with these."""
    from emotional_avatar.handles.layout import HANDLE_LANDMARKS
    from emotional_avatar.templates.uv import handle_uvs

    out = np.array(handle_vertices, dtype=np.int64)
    where = handle_uvs(mesh, out)
    island_of_corner = np.repeat(where.islands, mesh.loop_totals)
    on_face = np.zeros(mesh.n_vertices, bool)
    on_face[mesh.corner_verts[island_of_corner == where.island]] = True
    used = np.zeros(mesh.n_vertices, bool)
    used[mesh.corner_verts] = True
    elsewhere = np.flatnonzero(used & ~on_face)
    for lm in landmarks:
        k = int(np.flatnonzero(HANDLE_LANDMARKS == lm)[0])
        out[k] = elsewhere[np.argmin(np.linalg.norm(mesh.vertices[elsewhere] - mesh.vertices[out[k]], axis=1))]
    return out
