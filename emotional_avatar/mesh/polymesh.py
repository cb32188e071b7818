"""A polygon mesh stored the way Blender stores one: vertices, and polygons as runs of corners."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError


@dataclass
class PolyMesh:
    """Vertices and polygons of any size (tris, quads, n-gons).

    ``corner_verts[loop_starts[p] : loop_starts[p] + loop_totals[p]]`` are polygon p's vertices,
    as in Blender's ``mesh.polygons`` / ``mesh.loops``. UVs, when present, are per corner
    (``corner_uvs``, shape (n_corners, 2)), again as in Blender's UV layers.
    """

    vertices: np.ndarray                      # (n, 3) float64
    loop_starts: np.ndarray                   # (n_polygons,) int64
    loop_totals: np.ndarray                   # (n_polygons,) int64
    corner_verts: np.ndarray                  # (n_corners,) int64
    corner_uvs: np.ndarray | None = None      # (n_corners, 2) float64
    groups: dict[str, np.ndarray] = field(default_factory=dict)  # name -> polygon indices

    def __post_init__(self):
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64)
        self.loop_starts = np.asarray(self.loop_starts, dtype=np.int64)
        self.loop_totals = np.asarray(self.loop_totals, dtype=np.int64)
        self.corner_verts = np.asarray(self.corner_verts, dtype=np.int64)
        self.validate()

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def from_polygons(cls, vertices, polygons, corner_uvs=None, groups=None) -> "PolyMesh":
        """Build from a list of vertex-index sequences, one per polygon."""
        totals = np.array([len(p) for p in polygons], dtype=np.int64)
        starts = np.concatenate([[0], np.cumsum(totals)[:-1]]) if len(totals) else totals
        corners = np.concatenate([np.asarray(p, dtype=np.int64) for p in polygons]) if len(polygons) else np.zeros(0, np.int64)
        return cls(vertices, starts, totals, corners, corner_uvs, groups or {})

    @classmethod
    def from_triangles(cls, vertices, triangles) -> "PolyMesh":
        tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        return cls(vertices, np.arange(len(tri)) * 3, np.full(len(tri), 3), tri.ravel())

    # -- checks -------------------------------------------------------------------------------
    def validate(self) -> None:
        """Raise InvalidInputError when the arrays do not describe a mesh."""
        v = self.vertices
        if v.ndim != 2 or v.shape[1] != 3:
            raise InvalidInputError(f"vertices must have shape (n, 3), got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise InvalidInputError("vertices contain NaN or infinite coordinates")
        if len(self.loop_starts) != len(self.loop_totals):
            raise InvalidInputError("loop_starts and loop_totals differ in length")
        if len(self.loop_totals) and self.loop_totals.min() < 3:
            raise InvalidInputError("a polygon has fewer than 3 corners")
        if int(self.loop_totals.sum()) != len(self.corner_verts):
            raise InvalidInputError("corner count does not match the polygon sizes")
        if len(self.corner_verts) and (self.corner_verts.min() < 0 or self.corner_verts.max() >= len(v)):
            raise InvalidInputError("a polygon refers to a vertex that does not exist")
        if self.corner_uvs is not None:
            self.corner_uvs = np.asarray(self.corner_uvs, dtype=np.float64)
            if self.corner_uvs.shape != (len(self.corner_verts), 2):
                raise InvalidInputError("corner_uvs must have one (u, v) per polygon corner")

    # -- views --------------------------------------------------------------------------------
    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_polygons(self) -> int:
        return len(self.loop_totals)

    def polygons(self) -> list[np.ndarray]:
        """Vertex indices of each polygon (a list: polygons differ in size)."""
        return np.split(self.corner_verts, np.cumsum(self.loop_totals)[:-1])

    def triangulate(self) -> tuple[np.ndarray, np.ndarray]:
        """Fan-triangulate every polygon.

        Returns ``(triangles (m, 3) int64, polygon_of_triangle (m,) int64)`` so that results on
        triangles can be mapped back to the original polygons. Vertex indices are unchanged.
        """
        n_tris = self.loop_totals - 2
        poly_of_tri = np.repeat(np.arange(self.n_polygons), n_tris)
        # k-th triangle of polygon p uses corners (0, k+1, k+2) of p
        first_tri = np.concatenate([[0], np.cumsum(n_tris)[:-1]]) if len(n_tris) else n_tris
        k = np.arange(len(poly_of_tri)) - first_tri[poly_of_tri]
        base = self.loop_starts[poly_of_tri]
        tri = np.stack([self.corner_verts[base], self.corner_verts[base + k + 1],
                        self.corner_verts[base + k + 2]], axis=1)
        return tri, poly_of_tri

    def submesh(self, polygon_mask: np.ndarray) -> tuple["PolyMesh", np.ndarray]:
        """Keep the selected polygons and the vertices they use.

        Returns ``(mesh, old_index_of_new_vertex)``; groups are carried over where they survive.
        """
        polygon_mask = np.asarray(polygon_mask, dtype=bool)
        keep_corner = np.repeat(polygon_mask, self.loop_totals)
        corners = self.corner_verts[keep_corner]
        used = np.unique(corners)
        new_index = np.full(self.n_vertices, -1, dtype=np.int64)
        new_index[used] = np.arange(len(used))
        totals = self.loop_totals[polygon_mask]
        starts = np.concatenate([[0], np.cumsum(totals)[:-1]]) if len(totals) else totals
        uvs = None if self.corner_uvs is None else self.corner_uvs[keep_corner]
        old_to_new_poly = np.full(self.n_polygons, -1, dtype=np.int64)
        old_to_new_poly[polygon_mask] = np.arange(int(polygon_mask.sum()))
        groups = {}
        for name, polys in self.groups.items():
            kept = old_to_new_poly[polys]
            kept = kept[kept >= 0]
            if len(kept):
                groups[name] = kept
        return PolyMesh(self.vertices[used], starts, totals, new_index[corners], uvs, groups), used
