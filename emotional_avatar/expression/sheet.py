"""A contact sheet: a grid of frames with their landmarks and labels drawn on, for checking by eye."""

from __future__ import annotations

import numpy as np


def draw(rgb: np.ndarray, landmarks: np.ndarray | None, caption: str) -> np.ndarray:
    """A copy of ``rgb`` with landmark dots and a caption."""
    import cv2

    out = rgb.copy()
    if landmarks is not None:
        for x, y in landmarks[:, :2].astype(int):
            cv2.circle(out, (int(x), int(y)), 1, (0, 255, 0), -1)
    cv2.putText(out, caption, (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 0), 4)
    cv2.putText(out, caption, (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (255, 255, 0), 2)
    return out


def contact_sheet(tiles: list[np.ndarray], columns: int = 6, tile_width: int = 320) -> np.ndarray:
    """Tiles (RGB, any size) scaled to ``tile_width`` and laid out row by row."""
    import cv2

    scaled = [cv2.resize(t, (tile_width, int(t.shape[0] * tile_width / t.shape[1]))) for t in tiles]
    height = max(t.shape[0] for t in scaled)
    scaled = [cv2.copyMakeBorder(t, 0, height - t.shape[0], 0, 0, cv2.BORDER_CONSTANT) for t in scaled]
    while len(scaled) % columns:
        scaled.append(np.zeros_like(scaled[0]))
    rows = [np.hstack(scaled[i:i + columns]) for i in range(0, len(scaled), columns)]
    return np.vstack(rows)
