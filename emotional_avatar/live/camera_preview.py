"""The camera preview: the frame scaled down, landmarks and the label drawn, as Blender image pixels."""

from __future__ import annotations

import numpy as np

PREVIEW_WIDTH = 320


def preview_rgb(rgb: np.ndarray, landmarks: np.ndarray | None, caption: str, width: int = PREVIEW_WIDTH) -> np.ndarray:
    """A (h', width, 3) uint8 copy of ``rgb`` (h, w, 3) with ``landmarks`` (468, 3) image pixels drawn."""
    import cv2

    scale = width / rgb.shape[1]
    small = cv2.resize(rgb, (width, max(1, int(round(rgb.shape[0] * scale)))), interpolation=cv2.INTER_AREA)
    from ..expression.sheet import draw

    marks = None if landmarks is None else np.asarray(landmarks)[:, :2] * scale
    return draw(small, marks, caption)


def to_blender_pixels(rgb: np.ndarray) -> np.ndarray:
    """Flat float32 RGBA in Blender's order (rows bottom to top, values 0..1) for ``image.pixels.foreach_set``."""
    h, w, _ = rgb.shape
    out = np.ones((h, w, 4), dtype=np.float32)
    out[..., :3] = rgb[::-1]
    out[..., :3] *= np.float32(1.0 / 255.0)
    return out.ravel()
