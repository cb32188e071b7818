"""Eyeballs made by code: a UV sphere whose pole looks along +Z (the face's forward axis)."""

from __future__ import annotations

import numpy as np

from ..mesh import PolyMesh


def fit_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares sphere through ``points``: returns (centre, radius).

    Solves |p|^2 = 2 c.p + (r^2 - |c|^2), linear in c and the constant term.
    """
    p = np.asarray(points, dtype=np.float64)
    a = np.hstack([2 * p, np.ones((len(p), 1))])
    b = (p ** 2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    centre = sol[:3]
    return centre, float(np.sqrt(sol[3] + centre @ centre))


def uv_sphere(radius: float, rings: int = 16, segments: int = 24) -> PolyMesh:
    """A UV sphere centred at the origin, pole on +Z, with per-corner UVs (u around, v from the front).

    The front pole (+Z) sits at v = 1, so an iris drawn near the top of the UV square faces forward.
    """
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]                 # from the +Z pole, poles excluded
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), st * np.sin(phi), np.broadcast_to(ct, (len(theta), segments))], axis=-1)
    verts = np.vstack([[0, 0, 1], ring.reshape(-1, 3), [0, 0, -1]]) * radius
    front, back = 0, len(verts) - 1
    idx = lambda r, s: 1 + r * segments + (s % segments)          # noqa: E731 (tiny index helper)
    polys, uvs = [], []
    u = lambda s: s / segments                                      # noqa: E731
    v = lambda r: 1.0 - (r + 1) / rings                             # noqa: E731
    for s in range(segments):
        polys.append([front, idx(0, s), idx(0, s + 1)])
        uvs += [[u(s + 0.5), 1.0], [u(s), v(0)], [u(s + 1), v(0)]]
    for r in range(rings - 2):
        for s in range(segments):
            polys.append([idx(r, s), idx(r + 1, s), idx(r + 1, s + 1), idx(r, s + 1)])
            uvs += [[u(s), v(r)], [u(s), v(r + 1)], [u(s + 1), v(r + 1)], [u(s + 1), v(r)]]
    last = rings - 2
    for s in range(segments):
        polys.append([idx(last, s), back, idx(last, s + 1)])
        uvs += [[u(s), v(last)], [u(s + 0.5), 0.0], [u(s + 1), v(last)]]
    return PolyMesh.from_polygons(verts, polys, np.asarray(uvs))
