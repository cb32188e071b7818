"""Ray / triangle-mesh intersection, vectorised over triangles (Moller-Trumbore)."""

from __future__ import annotations

import numpy as np


def raycast(origins: np.ndarray, directions: np.ndarray, vertices: np.ndarray, triangles: np.ndarray,
            chunk: int = 16) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest hit of each ray on the mesh, both triangle sides.

    Returns ``(triangle (r,) int64 or -1, distance (r,) float64 or inf, barycentric (r, 3))``.
    Rays are processed ``chunk`` at a time against all triangles: a few hundred rays on a head
    of ~10k triangles takes milliseconds, and no acceleration structure has to be built.
    """
    origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    v0 = vertices[triangles[:, 0]]
    e1 = vertices[triangles[:, 1]] - v0
    e2 = vertices[triangles[:, 2]] - v0
    hit_tri = np.full(len(origins), -1, dtype=np.int64)
    hit_t = np.full(len(origins), np.inf)
    hit_bary = np.zeros((len(origins), 3))
    for start in range(0, len(origins), chunk):
        o = origins[start:start + chunk, None, :]
        d = directions[start:start + chunk, None, :]
        p = np.cross(d, e2[None])
        det = (e1[None] * p).sum(-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            s = o - v0[None]
            u = (s * p).sum(-1) * inv
            q = np.cross(s, e1[None])
            v = (d * q).sum(-1) * inv
            t = (e2[None] * q).sum(-1) * inv
        valid = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9)
        t = np.where(valid, t, np.inf)
        best = t.argmin(axis=1)
        rows = np.arange(len(best))
        found = np.isfinite(t[rows, best])
        index = np.arange(start, start + len(best))
        hit_tri[index[found]] = best[found]
        hit_t[index[found]] = t[rows, best][found]
        uu, vv = u[rows, best][found], v[rows, best][found]
        hit_bary[index[found]] = np.stack([1 - uu - vv, uu, vv], axis=1)
    return hit_tri, hit_t, hit_bary
