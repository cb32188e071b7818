"""How much of the head's turn each vertex takes: 1 on the head, fading down the neck to 0 at the cut.

Plain numpy over arrays, in the mesh's own frame and units: the up direction and every length come from
the face's handles (chin to forehead), so a Y-up head in decimetres, a Z-up one in centimetres and one
with an object transform all get the same weights. Blender's side (the vertex group and the Hook
modifier that reads it) is ``operators/adapters/head_turn.py``.
"""

from __future__ import annotations

import numpy as np

from ..handles.layout import HANDLE_LANDMARKS

CHIN, FOREHEAD = 152, 10              # FaceMesh landmarks among the handles
NO_NECK = 0.05                        # a mesh reaching less than this x the face height below the chin has no neck
BANDS = 12                            # height bands below the chin, to find the neck (the narrowest one)
SHOULDER = (1.6, 2.4)                 # x the neck's radius: full turn inside, none beyond (below the neck)


def smoothstep(x: np.ndarray) -> np.ndarray:
    """``3x^2 - 2x^3`` of ``x`` clipped to 0..1: flat at both ends, so the fade has no crease."""
    t = np.clip(x, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def head_up(handles: np.ndarray) -> np.ndarray:
    """The face's unit up direction (chin to forehead) from its 100 handle positions (HANDLE_LANDMARKS order)."""
    order = list(HANDLE_LANDMARKS)
    up = handles[order.index(FOREHEAD)] - handles[order.index(CHIN)]
    return up / np.linalg.norm(up)


def _neck_radius(height: np.ndarray, radius: np.ndarray, low: float, chin: float) -> tuple[float, float]:
    """(radius, height) of the narrowest band between ``low`` and the chin: the neck (median distance
    from the axis; the shoulders and the jaw are wider)."""
    edges = np.linspace(low, chin, BANDS + 1)
    best = (np.inf, chin)
    for a, b in zip(edges[:-1], edges[1:]):
        inside = (height >= a) & (height < b)
        if inside.sum() >= 8:
            best = min(best, (float(np.median(radius[inside])), 0.5 * (a + b)))
    return best


def _along_neck(vertices: np.ndarray, pivot: np.ndarray, handles: np.ndarray):
    """(height above the pivot along the face's up, distance from the neck's axis) of each vertex, and
    the chin's height and the face's height (chin to forehead)."""
    v, h = np.asarray(vertices, dtype=np.float64), np.asarray(handles, dtype=np.float64)
    up = head_up(h)
    height = (v - pivot) @ up
    radius = np.linalg.norm((v - pivot) - np.outer(height, up), axis=1)
    order = list(HANDLE_LANDMARKS)
    chin = float((h[order.index(CHIN)] - pivot) @ up)
    return height, radius, chin, float((h[order.index(FOREHEAD)] - h[order.index(CHIN)]) @ up)


def _cut_height(height: np.ndarray, chin: float, boundary) -> float:
    """The top of the neck cut: the highest open-edge vertex in the lower half below the chin (not an eye's
    or the mouth's rim), else the lowest vertex."""
    low = float(height.min())
    if boundary is None:
        return low
    rim = np.asarray(boundary, dtype=np.int64)
    rim = rim[height[rim] < 0.5 * (low + chin)]
    return float(height[rim].max()) if len(rim) else low


def _shoulders(height: np.ndarray, radius: np.ndarray, chin: float) -> np.ndarray:
    """Factor (n,) taking the shoulders out: below the neck's narrowest band, 1 near its axis to 0 far out."""
    neck_r, neck_h = _neck_radius(height, radius, float(height.min()), chin)
    factor = np.ones(len(height))
    if np.isfinite(neck_r):
        below = height < neck_h
        inner, outer = SHOULDER[0] * neck_r, SHOULDER[1] * neck_r
        factor[below] = 1.0 - smoothstep((radius[below] - inner) / (outer - inner))
    return factor


def neck_weights(vertices: np.ndarray, pivot: np.ndarray, handles: np.ndarray,
                 boundary: np.ndarray | None = None) -> np.ndarray:
    """Head-turn weight (n,) in 0..1 of each vertex: 1 above the chin, smoothstep down to 0 at the neck cut.

    ``vertices`` (n, 3) and ``pivot`` (3,) (the rig's neck pivot) in the mesh's frame, ``handles`` the
    100 handle positions, ``boundary`` the indices of the vertices on open edges (the mesh's cuts, e.g.
    ``avatar.default.boundary_vertices``; without them the cut is the lowest vertex). Below the neck's
    narrowest band, vertices far from its axis (shoulders) fade to 0 too. A face without a neck (a mask
    ending at the chin) turns whole: all 1.
    """
    height, radius, chin, face = _along_neck(vertices, pivot, handles)
    if height.min() > chin - NO_NECK * face:
        return np.ones(len(height))
    cut = _cut_height(height, chin, boundary)
    return smoothstep((height - cut) / max(chin - cut, 1e-12)) * _shoulders(height, radius, chin)


def follower_weights(face_weights: np.ndarray, selection, spread) -> np.ndarray:
    """An accessory's weights (n_acc,) from the face's: at its LD points ``selection @ w`` (the binding's
    interpolation of the skin it sits on), spread over the accessory by ``spread`` (its basis:
    (k, 3) LD displacements -> (n_acc, 3)), as its shape follows the skin."""
    at_ld = np.asarray(selection @ np.asarray(face_weights, dtype=np.float64)).reshape(-1)
    moved = np.zeros((len(at_ld), 3))
    moved[:, 0] = at_ld
    return np.clip(np.asarray(spread(moved))[:, 0], 0.0, 1.0)


def rigid_weight(face_weights: np.ndarray, selection) -> float:
    """A rigid prop's single weight: the mean over its contact points (on the head, 1), so it stays rigid."""
    return float(np.clip(np.mean(selection @ np.asarray(face_weights, dtype=np.float64)), 0.0, 1.0))
