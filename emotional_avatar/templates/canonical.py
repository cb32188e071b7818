"""The canonical face the built-in templates are drawn on: 100 handle landmarks on a 1024x1024 canvas."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

CANVAS = 1024
CANONICAL_PATH = Path(__file__).with_name("canonical_face.json")


@lru_cache(maxsize=1)
def canonical_points() -> dict[int, np.ndarray]:
    """FaceMesh landmark index -> (x, y) pixel on the canonical canvas (x right, y down)."""
    doc = json.loads(CANONICAL_PATH.read_text())
    return {int(k): np.array(v, dtype=np.float64) for k, v in doc["points"].items()}
