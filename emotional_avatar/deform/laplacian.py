"""Cotangent Laplace–Beltrami stiffness matrix and lumped mass matrices, robust to bad triangles."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import InvalidInputError
from ..mesh import PolyMesh

# A triangle's doubled area is floored at this fraction of its summed squared edge lengths (an
# equilateral triangle has 2A / sum(l^2) = 0.289; the floor bites below angles of about 0.01 deg,
# capping cotangents near 5000). Flooring the shared denominator scales the
# triangle's three cotangents together, so each triangle's stiffness stays a non-negative multiple
# of a positive semi-definite matrix: weights stay finite and L stays PSD for slivers and needles.
SLIVER_FLOOR = 1e-4


def mesh_triangles(mesh: PolyMesh) -> np.ndarray:
    """Triangles ``(m, 3) int64`` of a PolyMesh (fan-triangulated n-gons), without those that repeat a vertex.

    Triangles with a repeated index have no area and no edge to weight; dropping them keeps the
    operators exact for the rest of the mesh.
    """
    tris, _ = mesh.triangulate()
    keep = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 2] != tris[:, 0])
    return tris[keep]


def _check(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if V.ndim != 2 or V.shape[1] != 3 or not np.all(np.isfinite(V)):
        raise InvalidInputError("vertex positions must be a finite (n, 3) array")
    if len(F) and (F.min() < 0 or F.max() >= len(V)):
        raise InvalidInputError("a triangle refers to a vertex that does not exist")
    return V, F


def _cotangents(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cotangent of the angle at each corner ``(m, 3)`` and doubled areas ``(m,)`` (unfloored)."""
    # edge opposite corner k runs between the other two corners
    e = [V[F[:, (k + 2) % 3]] - V[F[:, (k + 1) % 3]] for k in range(3)]
    double_area = np.linalg.norm(np.cross(e[0], e[1]), axis=1)
    sum_sq = sum(np.einsum("ij,ij->i", x, x) for x in e)
    denom = np.maximum(double_area, SLIVER_FLOOR * sum_sq)
    denom = np.where(denom > 0, denom, 1.0)       # all edges zero: dots are zero, weights zero
    # cot at corner k = (a . b) / |a x b| with a, b the edges leaving corner k
    cot = np.stack([-np.einsum("ij,ij->i", e[(k + 1) % 3], e[(k + 2) % 3]) / denom for k in range(3)], axis=1)
    return cot, double_area


def cotangent_laplacian(V: np.ndarray, F: np.ndarray) -> sp.csc_matrix:
    """Positive semi-definite cotangent stiffness matrix ``L (n, n)``, ``L_ij = -(cot a + cot b) / 2``.

    Parameters
    ----------
    V : (n, 3) float64 vertex positions.
    F : (m, 3) int64 triangles (use :func:`mesh_triangles` for a PolyMesh).

    Returns
    -------
    csc_matrix (n, n) float64 with rows summing to zero; equal to ``-igl.cotmatrix(V, F)`` on
    well-shaped triangles (Pinkall & Polthier 1993; Meyer et al. 2003). Rows of loose vertices are
    zero. Near-degenerate triangles are handled by :data:`SLIVER_FLOOR`.
    """
    V, F = _check(V, F)
    cot, _ = _cotangents(V, F)
    n = len(V)
    # corner k weights the edge between the two other corners
    i = np.concatenate([F[:, (k + 1) % 3] for k in range(3)])
    j = np.concatenate([F[:, (k + 2) % 3] for k in range(3)])
    w = 0.5 * np.concatenate([cot[:, k] for k in range(3)])
    rows = np.concatenate([i, j, i, j])
    cols = np.concatenate([j, i, i, j])
    vals = np.concatenate([-w, -w, w, w])
    return sp.csc_matrix((vals, (rows, cols)), shape=(n, n))


def mass_matrix(V: np.ndarray, F: np.ndarray, kind: str = "voronoi") -> sp.dia_matrix:
    """Lumped (diagonal) mass matrix ``M (n, n)``: the area each vertex stands for.

    ``kind="voronoi"``: mixed Voronoi areas (Meyer et al. 2003), as ``igl.massmatrix(..., VORONOI)``
    (obtuse triangles give half their area to the obtuse corner, a quarter to each other);
    ``kind="barycentric"``: a third of each triangle per corner. Loose vertices get zero mass.
    """
    V, F = _check(V, F)
    if kind not in ("voronoi", "barycentric"):
        raise InvalidInputError(f"unknown mass matrix kind {kind!r}")
    n = len(V)
    _, double_area = _cotangents(V, F)
    area = 0.5 * double_area
    if kind == "barycentric":
        corner = np.repeat(area[:, None] / 3.0, 3, axis=1)
    else:
        corner = _voronoi_corners(V, F, area)
    mass = np.bincount(F.ravel(), weights=corner.ravel(), minlength=n)
    return sp.diags(mass)


def _voronoi_corners(V: np.ndarray, F: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Mixed Voronoi area of each triangle corner ``(m, 3)``."""
    lsq = np.stack([np.sum((V[F[:, (k + 2) % 3]] - V[F[:, (k + 1) % 3]]) ** 2, axis=1) for k in range(3)], axis=1)
    # circumcentre barycentric coordinates are proportional to l_k^2 (l_a^2 + l_b^2 - l_k^2)
    bary = np.stack([lsq[:, k] * (lsq[:, (k + 1) % 3] + lsq[:, (k + 2) % 3] - lsq[:, k]) for k in range(3)], axis=1)
    total = bary.sum(axis=1, keepdims=True)
    partial = np.divide(bary, total, out=np.full_like(bary, 1.0 / 3.0), where=total > 0) * area[:, None]
    corner = np.stack([0.5 * (partial[:, (k + 1) % 3] + partial[:, (k + 2) % 3]) for k in range(3)], axis=1)
    for k in range(3):
        obtuse = bary[:, k] < 0        # the angle at corner k is obtuse
        corner[obtuse] = 0.25 * area[obtuse, None]
        corner[obtuse, k] = 0.5 * area[obtuse]
    return corner
