"""Choosing an accessory's LD (linear-deformation) points and reading ST/LD points from groups."""

from __future__ import annotations

import numpy as np

from ..deform import components, mesh_triangles
from ..errors import InvalidInputError
from ..mesh import PolyMesh
from ..geometry.closest import Surface

# LD points are accessory vertices closer to the skin than this many mean face-edge lengths:
# the layer that touches the skin, whatever the mesh's units.
LD_DISTANCE_EDGES = 1.5

# Optional cap on automatic LD points. None by default: thinning short02's 1339 near-skin points to 300
# made it follow browInnerUp 4x worse (max 0.012 vs 0.003 dm), while the per-frame path through the
# composed map (n_acc x face handles) does not depend on the LD count at all.
MAX_LD_POINTS = None


def mean_edge_length(V: np.ndarray, F: np.ndarray) -> float:
    """Mean length of the triangle edges ``(F (m, 3))`` of ``V``."""
    e = np.concatenate([V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 1]], V[F[:, 0]] - V[F[:, 2]]])
    return float(np.linalg.norm(e, axis=1).mean())


def choose_ld_points(surface: Surface, accessory: PolyMesh, aligned: np.ndarray,
                     distance: float | None = None, max_points: int | None = MAX_LD_POINTS) -> np.ndarray:
    """LD points chosen automatically: accessory vertices within ``distance`` of the skin.

    ``aligned (n, 3)`` are the accessory's vertices after the similarity transform. ``distance``
    defaults to :data:`LD_DISTANCE_EDGES` mean face-edge lengths. Every connected piece of the
    accessory that would get no LD point (a strand that floats off the skin) gets its vertex
    closest to the skin, so that every piece follows the face rather than stand still. Beyond
    ``max_points``, the near-skin points are thinned by farthest-point sampling (evenly spread); the
    one-per-piece points are always kept.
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
    pieces = first[~has_ld[labels[first]]]
    chosen = np.flatnonzero(near)
    if max_points is not None and len(chosen) + len(pieces) > max_points:
        keep = max(max_points - len(pieces), 3)
        chosen = chosen[farthest_point_sample(aligned[chosen], min(keep, len(chosen)))]
    return np.unique(np.concatenate([chosen, pieces])).astype(np.int64)


def farthest_point_sample(points: np.ndarray, count: int) -> np.ndarray:
    """Indices of ``count`` rows of ``points (n, 3)`` spread out greedily (starting nearest the centroid)."""
    start = int(np.argmin(np.linalg.norm(points - points.mean(axis=0), axis=1)))
    chosen = [start]
    dist = np.linalg.norm(points - points[start], axis=1)
    for _ in range(count - 1):
        chosen.append(int(dist.argmax()))
        dist = np.minimum(dist, np.linalg.norm(points - points[chosen[-1]], axis=1))
    return np.array(chosen, dtype=np.int64)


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
