"""Keyframe reduction: drop keys that linear interpolation between their neighbours reproduces."""

from __future__ import annotations

import numpy as np


def reduce_keys(frames: np.ndarray, values: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices of the keys to keep so that the linear curve through them stays within ``tolerance``
    of every original value (Ramer-Douglas-Peucker on the value axis). First and last are kept.
    """
    frames = np.asarray(frames, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    n = len(frames)
    if tolerance <= 0 or n <= 2:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        inner = np.arange(a + 1, b)
        t = (frames[inner] - frames[a]) / (frames[b] - frames[a])
        error = np.abs(values[inner] - (values[a] + t * (values[b] - values[a])))
        worst = int(error.argmax())
        if error[worst] > tolerance:
            split = int(inner[worst])
            keep[split] = True
            stack += [(a, split), (split, b)]
    return np.flatnonzero(keep)
