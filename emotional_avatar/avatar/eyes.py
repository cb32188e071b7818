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


def _rotation_towards(direction: np.ndarray, degrees: float) -> np.ndarray:
    """(3, 3) rotation turning the +Z pole ``degrees`` towards ``direction`` (a unit vector across +Z)."""
    axis = np.cross([0.0, 0.0, 1.0], direction)
    axis /= np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = np.radians(degrees)
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k          # Rodrigues


#: where each gaze key turns the pole, in the core frame: left is the avatar's own left (+x), up is +y
GAZE_DIRECTIONS = {"left": (1.0, 0.0, 0.0), "right": (-1.0, 0.0, 0.0), "up": (0.0, 1.0, 0.0), "down": (0.0, -1.0, 0.0)}


def gaze_offsets(vertices: np.ndarray, degrees: float) -> dict[str, np.ndarray]:
    """Per-vertex offsets (n, 3) of the eyeball turned about its centre (the origin) by ``degrees`` towards
    each of ``GAZE_DIRECTIONS``: direction name -> offsets.

    A shape key is linear in its value, so at 0.5 the sphere is a blend half-way, not a turn by half the
    angle: the pole points degrees/2 away, and the sphere is cos(degrees/2) of its radius there (3.4% smaller
    at 30 degrees: a hair further behind the lids, never through them).
    """
    v = np.asarray(vertices, dtype=np.float64)
    return {name: v @ _rotation_towards(np.asarray(d), degrees).T - v for name, d in GAZE_DIRECTIONS.items()}
