"""UV islands of a PolyMesh and where the handle vertices sit on them.

A vertex on a UV seam has one UV per island it borders. Alignment uses one island — the one holding
most handle vertices (the face) — and each handle's UV on that island; handles that only appear on
other islands (e.g. eyelids unwrapped apart) are left out of the warp.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import InvalidInputError
from ..mesh import PolyMesh

UV_DECIMALS = 5                     # corners of one vertex whose UVs agree to this are one UV vertex


def uv_islands(mesh: PolyMesh) -> np.ndarray:
    """Island label (n_polygons,) int64: polygons joined by shared UV vertices (same vertex, same UV)."""
    if mesh.corner_uvs is None:
        raise InvalidInputError("the mesh has no UV map: unwrap it (or add a UV map) first")
    key = np.concatenate([mesh.corner_verts[:, None].astype(np.float64),
                          np.round(mesh.corner_uvs, UV_DECIMALS)], axis=1)
    _, uv_vertex = np.unique(key, axis=0, return_inverse=True)
    uv_vertex = uv_vertex.ravel()
    poly_of_corner = np.repeat(np.arange(mesh.n_polygons), mesh.loop_totals)
    n_p, n_u = mesh.n_polygons, int(uv_vertex.max()) + 1
    graph = coo_matrix((np.ones(len(poly_of_corner)), (poly_of_corner, n_p + uv_vertex)),
                       shape=(n_p + n_u, n_p + n_u))
    _, labels = connected_components(graph, directed=False)
    _, labels = np.unique(labels[:n_p], return_inverse=True)
    return labels.astype(np.int64)


@dataclass
class HandleUVs:
    """Handles on the face island: ``uv`` (100, 2) (NaN where a handle is not on it), ``island``."""

    uv: np.ndarray
    island: int
    islands: np.ndarray                 # (n_polygons,) labels
    on_island: np.ndarray               # (100,) bool
    multi_island: np.ndarray            # (100,) bool: the handle vertex has corners on several islands


def handle_uvs(mesh: PolyMesh, handle_vertices, islands: np.ndarray | None = None) -> HandleUVs:
    """UV of each handle vertex on the island that holds most handles."""
    handle_vertices = np.asarray(handle_vertices, dtype=np.int64)
    if handle_vertices.ndim != 1 or len(handle_vertices) == 0 or handle_vertices.min() < 0 \
            or handle_vertices.max() >= mesh.n_vertices:
        raise InvalidInputError("handle vertices do not index this mesh: run Avatar Set-up again")
    islands = uv_islands(mesh) if islands is None else islands
    island_of_corner = np.repeat(islands, mesh.loop_totals)
    pairs = []                                          # (handle k, island, corner)
    for k, v in enumerate(handle_vertices):
        corners = np.flatnonzero(mesh.corner_verts == v)
        pairs.extend((k, island_of_corner[c], c) for c in corners)
    if not pairs:
        raise InvalidInputError("no handle vertex is used by a polygon")
    pairs = np.array(pairs, dtype=np.int64)
    per_island = np.unique(pairs[:, :2], axis=0)        # each handle once per island
    counts = np.bincount(per_island[:, 1], minlength=int(islands.max()) + 1)
    island = int(counts.argmax())
    uv = np.full((len(handle_vertices), 2), np.nan)
    for k in range(len(handle_vertices)):
        rows = pairs[(pairs[:, 0] == k) & (pairs[:, 1] == island)]
        if len(rows):
            uv[k] = mesh.corner_uvs[rows[:, 2]].mean(axis=0)
    multi = np.bincount(per_island[:, 0], minlength=len(handle_vertices)) > 1
    return HandleUVs(uv, island, islands, ~np.isnan(uv[:, 0]), multi)


def island_triangles_uv(mesh: PolyMesh, islands: np.ndarray, island: int) -> np.ndarray:
    """(m, 3, 2) UV triangles of the polygons on ``island`` (fan-triangulated)."""
    tri_poly = np.repeat(np.arange(mesh.n_polygons), mesh.loop_totals - 2)
    first = np.concatenate([[0], np.cumsum(mesh.loop_totals - 2)[:-1]])
    k = np.arange(len(tri_poly)) - first[tri_poly]
    base = mesh.loop_starts[tri_poly]
    corners = np.stack([base, base + k + 1, base + k + 2], axis=1)
    keep = islands[tri_poly] == island
    return mesh.corner_uvs[corners[keep]]
