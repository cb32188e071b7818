"""Measures of an accessory fit: distance to a reference fit and change of clearance from the skin."""

from __future__ import annotations

import numpy as np

from ..geometry.closest import Surface


def point_errors(points: np.ndarray, reference: np.ndarray) -> dict:
    """Mean and max distance between corresponding rows of ``points`` and ``reference`` ``(n, 3)``."""
    d = np.linalg.norm(np.asarray(points) - np.asarray(reference), axis=1)
    return {"mean": float(d.mean()), "max": float(d.max())}


def clearance_change(rest_surface: Surface, rest_points: np.ndarray, surface: Surface, points: np.ndarray,
                     near: float) -> dict:
    """How the accessory's distance from the skin changed, over vertices within ``near`` of the rest skin.

    ``gap``: the largest growth of the (signed) distance from the skin; ``penetration``: the deepest
    point below the skin among points that were on or above it at rest (0 when none went in).
    """
    before = rest_surface.closest(rest_points).signed_distance
    after = surface.closest(points).signed_distance
    close = np.abs(before) <= near
    change = (after - before)[close]
    went_in = close & (before >= 0) & (after < 0)
    return {"gap": float(max(change.max(initial=0.0), 0.0)),
            "penetration": float(-after[went_in].min()) if np.any(went_in) else 0.0,
            "mean_abs_change": float(np.abs(change).mean()) if len(change) else 0.0,
            "points": int(close.sum())}
