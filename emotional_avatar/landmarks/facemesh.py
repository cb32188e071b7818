"""FaceMesh v1: 468 3D landmarks and a face-presence score from a rotated 192x192 crop."""

from __future__ import annotations

import numpy as np

from ..assets.paths import model_path
from .tflite import load_tflite, outputs_by_size
from .roi import Roi

CROP_SIZE = 192
N_LANDMARKS = 468


class FaceMesh:
    """FaceMesh v1 through ``cv2.dnn``. Set up once; ``run(rgb, roi)`` per frame."""

    def __init__(self, path=None):
        self.net = load_tflite(path or model_path("face_landmarks"))
        self._outputs = self.net.getUnconnectedOutLayersNames()

    def crop(self, rgb: np.ndarray, roi: Roi, height: int = CROP_SIZE) -> np.ndarray:
        """The upright 192x192 RGB crop the network sees (uint8); ``height`` > 192 continues it towards the chin."""
        import cv2

        m = roi.image_to_crop(CROP_SIZE)
        return cv2.warpAffine(rgb, m, (CROP_SIZE, height), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)

    def shifted_crops(self, rgb: np.ndarray, roi: Roi, shifts: tuple[float, ...]) -> list[np.ndarray]:
        """The crops of ``roi.shifted(s)`` for every shift.

        Shifts a whole number of crop pixels apart are rows of one taller crop (the same pixels from one
        warp instead of one warp per crop, ~0.25 ms a frame saved); other shifts are warped one by one.
        """
        rows = [(max(shifts) - s) * CROP_SIZE for s in shifts]       # where each crop starts in the tall one
        if len(shifts) == 1 or not np.allclose(rows, np.round(rows), atol=1e-6):
            return [self.crop(rgb, roi.shifted(s)) for s in shifts]
        starts = [int(round(r)) for r in rows]
        tall = self.crop(rgb, roi.shifted(max(shifts)), CROP_SIZE + max(starts))
        return [tall[start:start + CROP_SIZE] for start in starts]

    def run(self, rgb: np.ndarray, roi: Roi, crop: np.ndarray | None = None) -> tuple[np.ndarray, float]:
        """Landmarks (468, 3) float64 in image pixels (z in the same scale) and the presence score in [0, 1].

        ``crop``: this roi's crop if already made (``shifted_crops``).
        """
        crop = self.crop(rgb, roi) if crop is None else crop
        blob = crop.astype(np.float32).transpose(2, 0, 1)[None] * (1.0 / 255.0)   # RGB in [0, 1], NCHW
        out = outputs_by_size(self.net, blob, {"landmarks": N_LANDMARKS * 3, "presence": 1}, self._outputs)
        points = out["landmarks"].reshape(N_LANDMARKS, 3).astype(np.float64)
        presence = 1.0 / (1.0 + np.exp(-float(np.clip(out["presence"].ravel()[0], -100, 100))))
        return roi.crop_to_image(points, CROP_SIZE), presence
