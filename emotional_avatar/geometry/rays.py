"""Ray / triangle intersection (Moller-Trumbore, both triangle sides), vectorised over rays and triangles.

Rays go ``chunk`` at a time against all triangles: a few hundred rays on a head of ~10k triangles take
milliseconds, and no acceleration structure has to be built.
"""

from __future__ import annotations

import numpy as np

#: |det| at or below this: the ray runs parallel to the triangle's plane (no hit)
PARALLEL = 1e-12


def _intersect(o: np.ndarray, d: np.ndarray, v0: np.ndarray, e1: np.ndarray, e2: np.ndarray, parallel: float):
    """Barycentric ``u``, ``v``, depth ``t`` (r, t) of rays ``o``, ``d`` (r, 1, 3) on triangles ``v0 + (e1, e2)``
    (t, 3) each, and whether the ray meets the triangle at all (inside it, not parallel; any depth)."""
    h = np.cross(d, e2)
    det = (e1 * h).sum(-1)
    ok = np.abs(det) > parallel
    f = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = o - v0
    u = (s * h).sum(-1) * f
    q = np.cross(s, e1)
    v = (d * q).sum(-1) * f
    t = (e2 * q).sum(-1) * f
    return u, v, t, ok & (u >= 0) & (v >= 0) & (u + v <= 1)


def _chunks(origins, directions, chunk: int):
    origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    for start in range(0, len(origins), chunk):
        yield start, origins[start:start + chunk, None, :], directions[start:start + chunk, None, :]


def nearest_hits(origins: np.ndarray, directions: np.ndarray, vertices: np.ndarray, triangles: np.ndarray,
                 min_depth: float = 1e-9, chunk: int = 16) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest hit beyond ``min_depth`` of each ray (origins, directions (r, 3)) on the mesh V (n, 3), F (t, 3).

    Returns ``(triangle (r,) int64 or -1, depth (r,) float64 or inf, barycentric (r, 3))``; the depth is in
    units of each direction's length.
    """
    v0 = vertices[triangles[:, 0]]
    e1, e2 = vertices[triangles[:, 1]] - v0, vertices[triangles[:, 2]] - v0
    n = len(np.asarray(origins).reshape(-1, 3))
    hit_tri, hit_t, hit_bary = np.full(n, -1, dtype=np.int64), np.full(n, np.inf), np.zeros((n, 3))
    for start, o, d in _chunks(origins, directions, chunk):
        u, v, t, inside = _intersect(o, d, v0, e1, e2, PARALLEL)
        t = np.where(inside & (t > min_depth), t, np.inf)
        best = t.argmin(axis=1)
        rows = np.arange(len(best))
        found = np.isfinite(t[rows, best])
        index = np.arange(start, start + len(best))[found]
        hit_tri[index] = best[found]
        hit_t[index] = t[rows, best][found]
        uu, vv = u[rows, best][found], v[rows, best][found]
        hit_bary[index] = np.stack([1 - uu - vv, uu, vv], axis=1)
    return hit_tri, hit_t, hit_bary


def hits_within(origins: np.ndarray, directions: np.ndarray, corners: np.ndarray, min_depth,
                max_depth, parallel: float = PARALLEL, chunk: int = 16) -> np.ndarray:
    """Whether each ray (origins, directions (r, 3)) meets any triangle of ``corners`` (t, 3, 3) at a depth
    strictly between ``min_depth`` and ``max_depth`` (in units of the direction's length; one for all rays or
    one per ray): (r,) bool.

    Any triangle counts, not only the nearest: a ray through a shared edge may round to either side there.
    """
    v0, e1, e2 = corners[:, 0], corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    n = len(np.asarray(origins).reshape(-1, 3))
    low, high = (np.broadcast_to(np.asarray(x, dtype=np.float64), (n,))[:, None] for x in (min_depth, max_depth))
    hit = np.zeros(n, bool)
    for start, o, d in _chunks(origins, directions, chunk):
        _, _, t, inside = _intersect(o, d, v0, e1, e2, parallel)
        rays = slice(start, start + len(o))
        hit[rays] = np.any(inside & (t > low[rays]) & (t < high[rays]), axis=1)
    return hit


def segments_cross(starts: np.ndarray, ends: np.ndarray, corners: np.ndarray, margin: float = 1e-6) -> bool:
    """Whether any segment ``starts`` -> ``ends`` (s, 3) passes through a triangle of ``corners`` (t, 3, 3),
    its ends (``margin`` of its length) excluded."""
    starts = np.asarray(starts, dtype=np.float64)
    # det scales with the segment's length (not a unit direction): a far smaller parallel tolerance
    return bool(hits_within(starts, np.asarray(ends) - starts, corners, margin, 1 - margin, parallel=1e-18).any())
