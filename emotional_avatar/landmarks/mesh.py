"""FaceMesh v1: 468 3D landmarks and a face-presence score from a rotated 192x192 crop."""

from __future__ import annotations

import numpy as np

from ..assets.paths import model_path
from .network import load_tflite, outputs_by_size
from .roi import Roi

CROP_SIZE = 192
N_LANDMARKS = 468


class FaceMesh:
    """FaceMesh v1 through ``cv2.dnn``. Set up once; ``run(rgb, roi)`` per frame."""

    def __init__(self, path=None):
        self.net = load_tflite(path or model_path("face_landmarks"))
        self._outputs = self.net.getUnconnectedOutLayersNames()

    def crop(self, rgb: np.ndarray, roi: Roi) -> np.ndarray:
        """The upright 192x192 RGB crop the network sees (uint8)."""
        import cv2

        m = roi.image_to_crop(CROP_SIZE)
        return cv2.warpAffine(rgb, m, (CROP_SIZE, CROP_SIZE), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)

    def run(self, rgb: np.ndarray, roi: Roi) -> tuple[np.ndarray, float]:
        """Landmarks (468, 3) float64 in image pixels (z in the same scale) and the presence score in [0, 1]."""
        crop = self.crop(rgb, roi)
        blob = crop.astype(np.float32).transpose(2, 0, 1)[None] * (1.0 / 255.0)   # RGB in [0, 1], NCHW
        out = outputs_by_size(self.net, blob, {"landmarks": N_LANDMARKS * 3, "presence": 1}, self._outputs)
        points = out["landmarks"].reshape(N_LANDMARKS, 3).astype(np.float64)
        presence = 1.0 / (1.0 + np.exp(-float(np.clip(out["presence"].ravel()[0], -100, 100))))
        return roi.crop_to_image(points, CROP_SIZE), presence
