"""Choosing an accessory's LD (linear-deformation) points and reading ST/LD points from groups."""

from __future__ import annotations

import numpy as np

from ..deform import components, mesh_triangles
from ..errors import InvalidInputError
from ..mesh import PolyMesh
from .closest import Surface

# LD points are accessory vertices closer to the skin than this many mean face-edge lengths:
# the layer that touches the skin, whatever the mesh's units.
LD_DISTANCE_EDGES = 1.5


def mean_edge_length(V: np.ndarray, F: np.ndarray) -> float:
    """Mean length of the triangle edges ``(F (m, 3))`` of ``V``."""
    e = np.concatenate([V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 1]], V[F[:, 0]] - V[F[:, 2]]])
    return float(np.linalg.norm(e, axis=1).mean())


def choose_ld_points(surface: Surface, accessory: PolyMesh, aligned: np.ndarray,
                     distance: float | None = None) -> np.ndarray:
    """LD points chosen automatically: accessory vertices within ``distance`` of the skin.

    ``aligned (n, 3)`` are the accessory's vertices after the similarity transform. ``distance``
    defaults to :data:`LD_DISTANCE_EDGES` mean face-edge lengths. Every connected piece of the
    accessory that would get no LD point (a strand that floats off the skin) gets its vertex
    closest to the skin, so that every piece follows the face rather than stand still.
    Returns sorted vertex indices ``(k,) int64``.
    """
    if distance is None:
        distance = LD_DISTANCE_EDGES * mean_edge_length(surface.V, surface.F)
    gap = np.abs(surface.closest(aligned).signed_distance)
    near = gap <= distance
    labels = components(accessory.n_vertices, mesh_triangles(accessory))
    # per piece, the vertex with the smallest gap (lexsort: by piece, then by gap)
    order = np.lexsort((gap, labels))
    first = order[np.r_[True, labels[order][1:] != labels[order][:-1]]]
    has_ld = np.zeros(labels.max() + 1, dtype=bool)
    has_ld[labels[near]] = True
    near[first[~has_ld[labels[first]]]] = True
    return np.flatnonzero(near).astype(np.int64)


def group_vertices(mesh: PolyMesh, name: str) -> np.ndarray:
    """Vertices ``(k,) int64`` of the polygons in group ``name`` (an OBJ ``g``/``o`` group)."""
    if name not in mesh.groups:
        known = ", ".join(sorted(mesh.groups)) or "none"
        raise InvalidInputError(f"no group named {name!r} in the mesh (groups: {known})")
    polys = mesh.groups[name]
    corners = np.concatenate([np.arange(s, s + t) for s, t in zip(mesh.loop_starts[polys], mesh.loop_totals[polys])])
    return np.unique(mesh.corner_verts[corners])


def st_pairs_from_groups(face: PolyMesh, accessory: PolyMesh, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """ST correspondences from groups present in both meshes: each group's vertex centroid on the
    accessory corresponds to the same group's centroid on the face.

    Returns ``(accessory_points (g, 3), face_points (g, 3))``.
    """
    acc = np.array([accessory.vertices[group_vertices(accessory, n)].mean(axis=0) for n in names]).reshape(-1, 3)
    face_pts = np.array([face.vertices[group_vertices(face, n)].mean(axis=0) for n in names]).reshape(-1, 3)
    return acc, face_pts
