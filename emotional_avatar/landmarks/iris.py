"""MediaPipe Iris on the two eye crops FaceMesh's landmarks define: eye contours and iris points in image pixels.

The network (``iris_landmark.tflite``, 64x64 RGB in [0, 1], NCHW) returns 71 eye-contour points and 5 iris
points (centre first) in crop pixels. It was trained on one eye side only (the eye on the image's left,
FaceMesh 33/133): the other eye's crop is mirrored before the network and its points mirrored back, as
MediaPipe's ``iris_landmark_cpu`` graph does. Both crops go through the network in one batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..assets.paths import model_path
from . import indices as ix
from .tflite import load_tflite, outputs_by_size

CROP_SIZE = 64
#: MediaPipe's eye crop: a square 2.3 times the corner-to-corner width, rotated by the eye line
EYE_SCALE = 2.3
N_CONTOUR, N_IRIS = 71, 5
#: eyes in the order the arrays hold them: FaceMesh's "right" (the subject's right, 33/133, on the image's
#: left in an unmirrored photo) then "left" (362/263); each pair runs from the image's left to its right
EYE_CORNERS = ((ix.RIGHT_EYE_OUTER, ix.RIGHT_EYE_INNER), (ix.LEFT_EYE_INNER, ix.LEFT_EYE_OUTER))
#: the second eye is mirrored for the network (the model knows the first eye's side only)
MIRRORED = (False, True)
#: contour indices (of the 71, after mirroring back) of the corners and the lids: MediaPipe's contour starts
#: with the lower lid from the outer corner (0) to the inner corner (8), then the upper lid 9-15 (outer to
#: inner). 4 and 12 are the lids' midpoints (FaceMesh 145/159 on the first eye, 374/386 on the second).
CONTOUR_OUTER, CONTOUR_INNER = 0, 8
CONTOUR_LOWER = (2, 3, 4, 5, 6)
CONTOUR_UPPER = (10, 11, 12, 13, 14)


@dataclass(frozen=True)
class EyePoints:
    """Both eyes of one frame, in image pixels (z in the same scale, relative to the crop's plane).

    contour (2, 71, 3), iris (2, 5, 3) float64; eye 0 is FaceMesh's right eye (33/133), eye 1 its left
    (362/263), see ``EYE_CORNERS``. ``iris[:, 0]`` is each iris centre.
    """

    contour: np.ndarray
    iris: np.ndarray


def eye_crop_maps(landmarks: np.ndarray) -> np.ndarray:
    """Affine maps (2, 2, 3) from image pixels to each eye's crop coordinates (float64).

    Crop coordinates are the network's: pixel i covers [i, i + 1), so the crop's middle is at 32.0. The
    second eye's map includes the mirror. The square is centred on the corners' midpoint, ``EYE_SCALE``
    times their distance wide, and turned so the corner line is horizontal (a head roll does not tilt it).
    """
    maps = np.empty((2, 2, 3))
    for eye, ((a, b), mirrored) in enumerate(zip(EYE_CORNERS, MIRRORED)):
        left, right = landmarks[a, :2], landmarks[b, :2]
        d = right - left
        width = max(float(np.hypot(d[0], d[1])), 1e-6)
        c, s = d / width
        k = CROP_SIZE / (EYE_SCALE * width)
        rotation = k * np.array([[c, s], [-s, c]])          # image -> upright crop, scaled
        centre = (left + right) / 2
        if mirrored:
            rotation[0] *= -1.0
        maps[eye, :, :2] = rotation
        maps[eye, :, 2] = CROP_SIZE / 2 - rotation @ centre
    return maps


def crop_to_image(points: np.ndarray, crop_map: np.ndarray) -> np.ndarray:
    """Points (n, 3) in crop coordinates back to image pixels through the inverse of ``crop_map`` (2, 3).

    The map's 2x2 part is a scaled rotation (possibly mirrored), so its inverse is its transpose over the
    squared scale; z is scaled like x and y.
    """
    linear = crop_map[:, :2]
    scale2 = float(linear[0, 0] ** 2 + linear[0, 1] ** 2)        # no LAPACK call for a 2x2 (see roi.py)
    xy = (points[:, :2] - crop_map[:, 2]) @ (linear / scale2)
    return np.hstack([xy, points[:, 2:3] / np.sqrt(scale2)])


class IrisModel:
    """MediaPipe Iris through ``cv2.dnn``. Set up once; ``run(rgb, landmarks)`` per frame."""

    def __init__(self, path=None):
        self.net = load_tflite(path or model_path("iris_landmarks"))
        self._outputs = self.net.getUnconnectedOutLayersNames()

    def crops(self, rgb: np.ndarray, maps: np.ndarray) -> np.ndarray:
        """The two 64x64 RGB eye crops (2, 64, 64, 3) uint8 the network sees (the second one mirrored)."""
        import cv2

        # warpAffine samples pixel centres at whole coordinates; the network's pixel i is centred at i + 0.5
        half = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 0.5]])
        return np.stack([cv2.warpAffine(rgb, m - half, (CROP_SIZE, CROP_SIZE), flags=cv2.INTER_LINEAR,
                                        borderMode=cv2.BORDER_REPLICATE) for m in maps])

    def run_crops(self, crops: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The network on crops (n, 64, 64, 3) uint8: contour (n, 71, 3) and iris (n, 5, 3) in crop coordinates."""
        n = len(crops)
        blob = crops.astype(np.float32).transpose(0, 3, 1, 2) * (1.0 / 255.0)    # RGB in [0, 1], NCHW
        out = outputs_by_size(self.net, blob, {"contour": n * N_CONTOUR * 3, "iris": n * N_IRIS * 3},
                              self._outputs)
        contour = out["contour"].reshape(n, N_CONTOUR, 3).astype(np.float64)
        iris = out["iris"].reshape(n, N_IRIS, 3).astype(np.float64)
        return contour, iris

    def run(self, rgb: np.ndarray, landmarks: np.ndarray) -> EyePoints:
        """Both eyes' contour and iris points in image pixels, from an RGB frame and its FaceMesh landmarks."""
        maps = eye_crop_maps(landmarks)
        return to_image(*self.run_crops(self.crops(rgb, maps)), maps)


def to_image(contour: np.ndarray, iris: np.ndarray, maps: np.ndarray) -> EyePoints:
    """``EyePoints`` in image pixels from both eyes' crop-coordinate points and their ``eye_crop_maps``."""
    return EyePoints(np.stack([crop_to_image(contour[e], maps[e]) for e in range(2)]),
                     np.stack([crop_to_image(iris[e], maps[e]) for e in range(2)]))
