"""The face crop the expression network reads: a square around the landmarks, upright by the eye line."""

from __future__ import annotations

import cv2
import numpy as np

from ..landmarks import indices as ix
from .expression_net import INPUT_SIZE

#: side of the crop as a share of the landmarks' larger extent; 1.0-1.2 scored alike on the dev half of the
#: labelled photos (bench/photos.py), 1.1 is the middle of that plateau
CROP_SCALE = 1.1


def face_crop(rgb: np.ndarray, landmarks: np.ndarray, scale: float = CROP_SCALE,
              size: int = INPUT_SIZE) -> np.ndarray:
    """(size, size, 3) uint8 crop of ``rgb`` around the (468, 3) pixel ``landmarks``, rolled upright.

    The eye line is turned horizontal (the network saw upright faces); the square's side is ``scale``
    times the larger extent of the upright landmarks; outside the frame is black, as face-api.js pads.
    """
    points = landmarks[:, :2].astype(np.float64)
    eye_line = points[ix.LEFT_EYE_OUTER] - points[ix.RIGHT_EYE_OUTER]
    angle = float(np.degrees(np.arctan2(eye_line[1], eye_line[0])))
    upright = cv2.getRotationMatrix2D((0.0, 0.0), angle, 1.0)
    turned = points @ upright[:, :2].T
    low, high = turned.min(axis=0), turned.max(axis=0)
    side = max(float((high - low).max()) * scale, 1.0)
    centre = upright[:, :2].T @ ((low + high) / 2)          # a rotation: its inverse is its transpose
    warp = cv2.getRotationMatrix2D((float(centre[0]), float(centre[1])), angle, size / side)
    warp[:, 2] += size / 2 - centre
    return cv2.warpAffine(rgb, warp, (size, size), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
