"""The inside of the default avatar's mouth: the skin that folds in behind the lips.

MakeHuman's body continues past the lips into a short mouth bag (its teeth and tongue are helper geometry,
dropped with the other helpers). Shaded as skin, an open mouth shows a bright, flat inside where a real
one is dark; FaceMesh then places the inner lip points on that bright patch and reads a mouth opened by a
surprise as nearly closed. The bag's polygons get a dark material of their own (``operators/adapters/avatar.py``).

Which polygons: inside the box around the teeth and tongue helpers, the skin whose normal points into an
enclosed space, i.e. a ray along the normal meets the head again within ``MAX_DEPTH``; the face's outer
skin looks out into open space.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..geometry.closest import vertex_normals
from ..geometry.rays import hits_within, nearest_hits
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


def opening_rim(mesh: PolyMesh, mouth_polygons: np.ndarray) -> np.ndarray:
    """The mouth's opening (the inner lip line) as a loop of vertex indices ``(k,)``: the longest loop of
    edges that only one of the mouth's inside polygons uses."""
    corners, starts, totals = mesh.corner_verts, mesh.loop_starts, mesh.loop_totals
    polygons = np.asarray(mouth_polygons, dtype=np.int64)
    edges = []
    for p in polygons:
        ring = corners[starts[p]:starts[p] + totals[p]]
        edges.append(np.stack([ring, np.roll(ring, -1)], axis=1))
    edges = np.sort(np.concatenate(edges), axis=1) if len(edges) else np.zeros((0, 2), np.int64)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    neighbours: dict[int, list[int]] = {}
    for a, b in unique[counts == 1]:
        neighbours.setdefault(int(a), []).append(int(b))
        neighbours.setdefault(int(b), []).append(int(a))
    loops, seen = [], set()
    for start in neighbours:
        if start in seen:
            continue
        loop, current = [start], start
        seen.add(start)
        while True:
            following = [v for v in neighbours[current] if v not in seen]
            if not following:
                break
            current = following[0]
            seen.add(current)
            loop.append(current)
        loops.append(loop)
    if not loops:
        raise InvalidInputError("the mouth's inside has no opening")
    return np.array(max(loops, key=len), dtype=np.int64)


def first_surface_inside_mouth(points: np.ndarray, direction: np.ndarray, vertices: np.ndarray,
                               triangles: np.ndarray, inside: np.ndarray, rim: np.ndarray,
                               lips: np.ndarray | None = None) -> np.ndarray:
    """Whether the first surface a ray from each of ``points (n, 3)`` along ``direction (3,)`` (or ``(n, 3)``)
    meets is the mouth's inside: a triangle flagged in ``inside (t,)`` (the bag behind the lips), the lid
    over the opening ``rim`` (a fan from its centre) or, when ``lips (t,)`` flags the lips' triangles, the
    lips' skin met from the air in front of it (a ray through the opening that meets a lip curled over it,
    as a smile curls the upper lip; a point inside a lip meets its skin from behind and fails). A point in
    the mouth, or in the flesh behind it, passes; one in front of the skin, in a lip or through a cheek
    meets the outer skin (or nothing) first. ``vertices (v, 3)``, ``triangles (t, 3)``: the head as it is posed.
    """
    centre = vertices[rim].mean(axis=0)
    lid = np.stack([rim, np.roll(rim, -1), np.full(len(rim), len(vertices))], axis=1)
    all_vertices = np.vstack([vertices, centre])
    all_triangles = np.vstack([triangles, lid])
    counts_as_inside = np.concatenate([np.asarray(inside, dtype=bool), np.ones(len(lid), dtype=bool)])
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    directions = np.broadcast_to(np.asarray(direction, dtype=np.float64), points.shape)
    hit, _, _ = nearest_hits(points, directions, all_vertices, all_triangles)
    found = np.maximum(hit, 0)
    ok = (hit >= 0) & counts_as_inside[found]
    if lips is not None:
        lip = np.concatenate([np.asarray(lips, dtype=bool), np.zeros(len(lid), dtype=bool)])
        corners = all_vertices[all_triangles[found]]
        normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])    # outward: the winding
        from_the_air = np.einsum("ij,ij->i", normal, directions) < 0
        ok |= (hit >= 0) & lip[found] & from_the_air
    return ok
