"""Closest points on a triangle mesh, vertex normals and signed distances, vectorised with a k-d tree."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..errors import InvalidInputError

# Candidate triangles per query, by centroid distance. On a mesh of even-sized triangles the closest
# triangle is always among the nearest few centroids; 16 leaves a wide margin for quads split in two.
CANDIDATES = 16


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals ``(n, 3)``; vertices without area get (0, 0, 0)."""
    face = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    normals = np.zeros_like(V, dtype=np.float64)
    for k in range(3):
        np.add.at(normals, F[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def closest_on_triangles(P: np.ndarray, A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Barycentric coordinates ``(N, 3)`` of the point of triangle (A, B, C) closest to P, row by row.

    Ericson, *Real-Time Collision Detection*, 5.1.5, with the early returns turned into masks that
    are applied from the last case to the first, so the first matching case wins. Degenerate
    triangles fall through to a vertex or edge case and never divide by zero.
    """
    def dot(x, y):
        return np.einsum("ij,ij->i", x, y)

    def div(a, b):
        return np.divide(a, b, out=np.zeros_like(a), where=b != 0)

    ab, ac = B - A, C - A
    d1, d2 = dot(ab, P - A), dot(ac, P - A)
    d3, d4 = dot(ab, P - B), dot(ac, P - B)
    d5, d6 = dot(ab, P - C), dot(ac, P - C)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    total = va + vb + vc
    v, w = div(vb, total), div(vc, total)
    bary = np.stack([1 - v - w, v, w], axis=1)
    bad_inside = total == 0
    bary[bad_inside] = (1.0, 0.0, 0.0)
    cases = [
        ((d1 <= 0) & (d2 <= 0), lambda: np.array([1.0, 0, 0])),
        ((d3 >= 0) & (d4 <= d3), lambda: np.array([0, 1.0, 0])),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), lambda: _edge(div(d1, d1 - d3), 0, 1)),
        ((d6 >= 0) & (d5 <= d6), lambda: np.array([0, 0, 1.0])),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), lambda: _edge(div(d2, d2 - d6), 0, 2)),
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), lambda: _edge(div(d4 - d3, (d4 - d3) + (d5 - d6)), 1, 2)),
    ]
    for mask, value in reversed(cases):
        if np.any(mask):
            val = value()
            bary[mask] = val[mask] if val.ndim == 2 else val
    return bary


def _edge(t: np.ndarray, i: int, j: int) -> np.ndarray:
    out = np.zeros((len(t), 3))
    out[:, i] = 1 - t
    out[:, j] = t
    return out


@dataclass
class SurfaceQuery:
    """Result of :meth:`Surface.closest`: triangle index, barycentric weights, point, signed distance."""

    triangle: np.ndarray     # (N,) int64
    weights: np.ndarray      # (N, 3) float64
    point: np.ndarray        # (N, 3) float64
    signed_distance: np.ndarray   # (N,) float64, positive on the side the normals point to


class Surface:
    """A triangle mesh prepared for closest-point and nearest-vertex queries."""

    def __init__(self, V: np.ndarray, F: np.ndarray):
        self.V = np.asarray(V, dtype=np.float64)
        self.F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
        if len(self.F) == 0:
            raise InvalidInputError("the face mesh has no triangles")
        self.normals = vertex_normals(self.V, self.F)
        self._centroids = cKDTree(self.V[self.F].mean(axis=1))
        self.used = np.unique(self.F)          # loose vertices are never binding targets
        self._vertices = cKDTree(self.V[self.used])

    def nearest_vertex(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(index (N,), distance (N,))`` of the nearest vertex that belongs to a triangle."""
        dist, idx = self._vertices.query(np.asarray(P, dtype=np.float64))
        return self.used[idx], dist

    def closest(self, P: np.ndarray) -> SurfaceQuery:
        """Closest surface points to ``P (N, 3)`` and their signed distances.

        The sign comes from the interpolated vertex normal at the closest point, which (unlike the
        face normal) is well defined on edges and corners.
        """
        P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
        k = min(CANDIDATES, len(self.F))
        _, cand = self._centroids.query(P, k=k)
        cand = np.asarray(cand).reshape(len(P), k)
        tri = self.F[cand.ravel()]
        Pk = np.repeat(P, k, axis=0)
        bary = closest_on_triangles(Pk, self.V[tri[:, 0]], self.V[tri[:, 1]], self.V[tri[:, 2]])
        points = np.einsum("ij,ijd->id", bary, self.V[tri])
        dist = np.linalg.norm(points - Pk, axis=1).reshape(len(P), k)
        best = dist.argmin(axis=1)
        pick = np.arange(len(P)) * k + best
        triangle = cand[np.arange(len(P)), best]
        weights, point = bary[pick], points[pick]
        normal = np.einsum("ij,ijd->id", weights, self.normals[self.F[triangle]])
        side = np.sign(np.einsum("ij,ij->i", P - point, normal))
        side[side == 0] = 1.0
        return SurfaceQuery(triangle, weights, point, side * dist[np.arange(len(P)), best])
