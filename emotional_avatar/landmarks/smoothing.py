"""One Euro filter (Casiez, Roussel & Vogel, CHI 2012) for landmark arrays.

A low-pass filter whose cut-off rises with speed: strong smoothing when the face is still (no jitter),
little when it moves (little lag). ``min_cutoff`` sets the still-face smoothing, ``beta`` how fast the
cut-off opens with speed.
"""

from __future__ import annotations

import numpy as np


def _alpha(cutoff: np.ndarray | float, dt: float) -> np.ndarray | float:
    tau = 1.0 / (2.0 * np.pi * cutoff)
    return 1.0 / (1.0 + tau / dt)


class OneEuroFilter:
    """Filters arrays of any fixed shape, element-wise.

    Parameters
    ----------
    min_cutoff : Hz, cut-off at zero speed (lower = smoother when still).
    beta : cut-off gain per unit of speed (higher = less lag when moving).
    d_cutoff : Hz, cut-off of the speed estimate.
    enabled : when False, ``__call__`` returns its input unchanged (the switch the UI exposes).
    """

    def __init__(self, min_cutoff: float = 1.0, beta: float = 0.05, d_cutoff: float = 1.0, enabled: bool = True):
        self.min_cutoff = min_cutoff
        self.beta = beta
        self.d_cutoff = d_cutoff
        self.enabled = enabled
        self.reset()

    def reset(self) -> None:
        """Forget the history (call when the face is lost, so a new face does not glide in)."""
        self._x: np.ndarray | None = None
        self._dx: np.ndarray | None = None
        self._t: float | None = None

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        """Filtered copy of ``x`` observed at time ``t`` (seconds)."""
        x = np.asarray(x, dtype=np.float64)
        if not self.enabled:
            return x
        if self._x is None or self._t is None or t <= self._t:
            self._x, self._dx, self._t = x.copy(), np.zeros_like(x), t
            return x.copy()
        dt = t - self._t
        dx = (x - self._x) / dt
        self._dx = self._dx + _alpha(self.d_cutoff, dt) * (dx - self._dx)
        cutoff = self.min_cutoff + self.beta * np.abs(self._dx)
        self._x = self._x + _alpha(cutoff, dt) * (x - self._x)
        self._t = t
        return self._x.copy()
