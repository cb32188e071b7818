"""The inside of the default avatar's mouth: the skin that folds in behind the lips.

MakeHuman's body continues past the lips into a short mouth bag (its teeth and tongue are helper geometry,
dropped with the other helpers). Shaded as skin, an open mouth shows a bright, flat inside where a real
one is dark; FaceMesh then places the inner lip points on that bright patch and reads a mouth opened by a
surprise as nearly closed. The bag's polygons get a dark material of their own (``operators/avatar.py``).

Which polygons: inside the box around the teeth and tongue helpers, the skin whose normal points into an
enclosed space, i.e. a ray along the normal meets the head again within ``MAX_DEPTH``; the face's outer
skin looks out into open space.
"""

from __future__ import annotations

import numpy as np

from ..geometry.closest import vertex_normals
from ..mesh import PolyMesh

#: the mouth region: the teeth and tongue helpers' box, grown by this much (decimetres)
MARGIN = 0.15
#: a ray along an inner normal meets the opposite wall of the bag within this distance (decimetres)
MAX_DEPTH = 1.2


def ray_hits_within(origins: np.ndarray, directions: np.ndarray, p: np.ndarray, max_depth: float,
                    min_depth: float = 1e-4) -> np.ndarray:
    """Whether each ray (origins, directions (m, 3)) meets a triangle of ``p`` (t, 3, 3) between the depths.

    Any wall counts, not only the nearest (``geometry.rays.nearest_hits`` keeps the nearest hit, and a ray through a
    shared edge can round the other way there: the bag's polygons were chosen with this test).
    """
    from ..geometry.rays import hits_within

    return hits_within(origins, directions, p, min_depth, max_depth)


def mouth_interior(mesh: PolyMesh, low: np.ndarray, high: np.ndarray, margin: float = MARGIN,
                   max_depth: float = MAX_DEPTH) -> np.ndarray:
    """Polygon mask (n_polygons,) of the mouth bag inside the box ``low``-``high`` (3,) grown by ``margin``."""
    triangles, _ = mesh.triangulate()
    normals = vertex_normals(mesh.vertices, triangles)
    v = mesh.vertices
    inside_box = np.all((v >= np.asarray(low) - margin) & (v <= np.asarray(high) + margin), axis=1)
    candidates = np.flatnonzero(inside_box)
    near = np.any(inside_box[triangles], axis=1)                    # only walls near the mouth can close it
    inner = np.zeros(len(v), bool)
    start = v[candidates] + 1e-3 * normals[candidates]
    inner[candidates] = ray_hits_within(start, normals[candidates], v[triangles[near]], max_depth)
    return np.logical_and.reduceat(inner[mesh.corner_verts], mesh.loop_starts)


#: the lips, in rings of polygons out from the mouth's opening: MakeHuman's lips are drawn by concentric
#: edge loops around the opening, so rings follow the lips' outline where a distance would cut across it
LIP_RINGS = 4


def lip_polygons(mesh: PolyMesh, mouth_polygons: np.ndarray, rings: int = LIP_RINGS) -> np.ndarray:
    """Polygons of the lips: the outer skin within ``rings`` polygon rings of the mouth's opening.

    The opening is where the mouth's inside meets the outer skin (the inner lip line). Each ring adds the
    outer polygons that share a vertex with the region so far.
    """
    inside = np.zeros(mesh.n_polygons, dtype=bool)
    inside[np.asarray(mouth_polygons, dtype=np.int64)] = True
    if not inside.any():
        return np.zeros(0, dtype=np.int64)
    corner_poly = np.repeat(np.arange(mesh.n_polygons), mesh.loop_totals)
    reached = np.zeros(mesh.n_vertices, dtype=bool)
    reached[mesh.corner_verts[inside[corner_poly]]] = True
    lips = np.zeros(mesh.n_polygons, dtype=bool)
    for _ in range(rings):
        ring = np.logical_or.reduceat(reached[mesh.corner_verts], mesh.loop_starts) & ~inside & ~lips
        lips |= ring
        reached[mesh.corner_verts[ring[corner_poly]]] = True
    return np.flatnonzero(lips)
