"""The record a frame source yields."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Frame:
    """rgb (h, w, 3) uint8; time in seconds since the source started; index counts frames from 0."""

    rgb: np.ndarray
    time: float
    index: int
    name: str = ""      # file name for image folders, empty otherwise
