"""Eyelids that close over the eyeball: the blink keys made from the ARKit face units, and a check that
no sclera shows through the lids.

The face mesh (MakeHuman hm08) tucks each lid's margin into the socket behind the eyeball: those lining
vertices face the eyeball and lie inside its sphere by design (28 per eye at rest on the default avatar).
The skin one sees is the lid's outward-facing surface; it must stay outside the sphere, or the sclera pokes
through it. ``keep_lids_outside`` holds that skin at least ``radius * (1 + margin)`` from the centre along
the sphere's normal; ``sclera_showing`` ray-casts what a viewer sees of the eyeball.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError

LID_MARGIN = 0.03             # of the eyeball's radius: the lid skin's clearance above the sphere
LID_REACH = 2.0               # radii from the centre: the skin around the eye that may be corrected
#: ARKit face units whose value 1 closes each eye (left = the avatar's own left, +x)
BLINK_UNITS = {"left": "eyeBlinkLeft", "right": "eyeBlinkRight"}


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unit area-weighted vertex normals (n, 3) of the triangles (m, 3) int."""
    v = np.asarray(vertices, dtype=np.float64)
    face = np.cross(v[triangles[:, 1]] - v[triangles[:, 0]], v[triangles[:, 2]] - v[triangles[:, 0]])
    out = np.zeros_like(v)
    for corner in range(3):
        np.add.at(out, triangles[:, corner], face)
    return out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)


def outward_skin_inside(vertices: np.ndarray, triangles: np.ndarray, centre: np.ndarray, radius: float,
                        margin: float = LID_MARGIN, reach: float = LID_REACH) -> np.ndarray:
    """Mask (n,) of skin vertices within ``reach`` radii that face away from the eyeball (their normal has a
    positive component along the sphere's normal) yet lie closer than ``radius * (1 + margin)`` to its
    centre: visible skin the sclera would poke through. The socket's lining faces the eyeball and is left out.
    """
    v = np.asarray(vertices, dtype=np.float64)
    rel = v - np.asarray(centre, dtype=np.float64)
    dist = np.linalg.norm(rel, axis=1)
    radial = rel / np.maximum(dist, 1e-12)[:, None]
    facing_out = (vertex_normals(v, triangles) * radial).sum(axis=1) > 0.0
    return facing_out & (dist < radius * (1.0 + margin)) & (dist < reach * radius)


def keep_lids_outside(rest: np.ndarray, offsets: np.ndarray, triangles: np.ndarray, centre: np.ndarray,
                      radius: float, margin: float = LID_MARGIN, reach: float = LID_REACH) -> np.ndarray:
    """A lid key's offsets (n, 3) with its outward-facing skin pushed out along the sphere's normal to
    ``radius * (1 + margin)`` where the key (at value 1) would sink it into the eyeball; returns a new array.

    ``rest`` (n, 3) is the face at rest and ``offsets`` (n, 3) the key at 1, both in the eyeball's frame
    (decimetres for the default avatar). Only the key's own vertices move (those it moves, within ``reach``
    radii). The key stays linear: a vertex's path from rest to closed is a straight line, so check
    intermediate values with ``outward_skin_inside`` as well.
    """
    rest = np.asarray(rest, dtype=np.float64)
    offsets = np.asarray(offsets, dtype=np.float64)
    if rest.shape != offsets.shape or rest.ndim != 2 or rest.shape[1] != 3:
        raise InvalidInputError(f"rest {rest.shape} and offsets {offsets.shape} must both be (n, 3)")
    if not radius > 0:
        raise InvalidInputError(f"the eyeball's radius must be positive, not {radius}")
    closed = rest + offsets
    sunk = outward_skin_inside(closed, triangles, centre, radius, margin, reach)
    sunk &= np.linalg.norm(offsets, axis=1) > 0
    rel = closed[sunk] - centre
    out = offsets.copy()
    out[sunk] = centre + rel * (radius * (1.0 + margin) / np.linalg.norm(rel, axis=1))[:, None] - rest[sunk]
    return out


def blink_offsets(avatar, side: str, margin: float = LID_MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """The blink key of one eye (``side`` "left" or "right", the avatar's own) on the default avatar:
    (head vertex idx, offsets (k, 3)) of its ARKit ``eyeBlink`` unit with the lids kept outside the eyeball.

    At value 1 the upper lid meets the lower one over the whole eye (see ``sclera_showing``).
    """
    if side not in BLINK_UNITS:
        raise InvalidInputError(f"no eye '{side}': 'left' or 'right'")
    centre = avatar.eye_centres[0 if side == "left" else 1]
    rest = avatar.head.vertices
    dense = keep_lids_outside(rest, avatar.face_unit_dense(BLINK_UNITS[side]), avatar.head.triangulate()[0],
                              centre, avatar.eye_radius, margin)
    idx = np.flatnonzero(np.abs(dense).sum(axis=1) > 0)
    return idx, dense[idx]


def _first_triangle_hits(origins: np.ndarray, direction: np.ndarray, v: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Distance (k,) along ``direction`` from each origin to the nearest triangle (inf: none); Moller-Trumbore."""
    a = v[tris[:, 0]]
    e1, e2 = v[tris[:, 1]] - a, v[tris[:, 2]] - a
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    usable = np.abs(det) > 1e-12
    inv = np.where(usable, 1.0 / np.where(usable, det, 1.0), 0.0)
    s = origins[:, None, :] - a[None]
    u = np.einsum("kmj,mj->km", s, p) * inv
    q = np.cross(s, e1[None])
    w = np.einsum("j,kmj->km", direction, q) * inv
    t = np.einsum("mj,kmj->km", e2, q) * inv
    hit = usable & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0)
    return np.where(hit, t, np.inf).min(axis=1)


def sclera_showing(vertices: np.ndarray, triangles: np.ndarray, centre: np.ndarray, radius: float,
                   view: np.ndarray, samples: int = 32) -> float:
    """Fraction of the eyeball's disc that a viewer far along ``view`` (a direction from the centre) sees as
    eyeball rather than skin: parallel rays on a ``samples`` x ``samples`` grid over the disc, each asking
    whether it meets the sphere before any of the face's triangles (m, 3). 0 = the lids cover the eye.
    """
    v = np.asarray(vertices, dtype=np.float64)
    centre = np.asarray(centre, dtype=np.float64)
    view = np.asarray(view, dtype=np.float64) / np.linalg.norm(view)
    side = np.cross(view, [0.0, 1.0, 0.0] if abs(view[1]) < 0.9 else [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    up = np.cross(view, side)
    grid = np.linspace(-1, 1, samples)
    x, y = np.meshgrid(grid, grid)
    disc = x ** 2 + y ** 2 < 1
    start = 6.0 * radius                       # well outside the lids and the brow
    origins = centre + start * view + radius * (x[disc][:, None] * side + y[disc][:, None] * up)
    along = (origins - centre) @ -view
    to_sphere = -along - np.sqrt(np.maximum(along ** 2 - ((origins - centre) ** 2).sum(1) + radius ** 2, 0.0))
    near = np.linalg.norm(v[triangles].mean(axis=1) - centre, axis=1) < start + radius
    skin = np.concatenate([_first_triangle_hits(chunk, -view, v, triangles[near])     # chunks bound the memory
                           for chunk in np.array_split(origins, max(1, len(origins) // 128))])
    return float(np.mean(to_sphere < skin))
