"""Head pose: similarity alignment of landmarks to a neutral on rigid points, and the head rotation."""

from __future__ import annotations

import numpy as np

from ..geometry.similarity import Similarity, umeyama  # noqa: F401  (re-exported)
from . import indices as ix

RIGID = np.array(ix.RIGID)


def align_to_neutral(landmarks: np.ndarray, neutral: np.ndarray) -> tuple[np.ndarray, Similarity]:
    """Landmarks (468, 3) moved onto ``neutral`` (468, 3) by the similarity fitted on the rigid points.

    Returns the aligned landmarks and the fit; ``fit.rotation`` maps the current head into the neutral's
    orientation, so the head's rotation relative to the neutral is its transpose.
    """
    fit = umeyama(landmarks[RIGID], neutral[RIGID])
    return fit.apply(landmarks), fit


def to_quaternion(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (3, 3), w >= 0."""
    m = rotation
    w = np.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def to_euler_degrees(rotation: np.ndarray) -> np.ndarray:
    """(pitch, yaw, roll) in degrees about the image x, y, z axes (R = Rz @ Ry @ Rx)."""
    m = rotation
    yaw = np.arcsin(-np.clip(m[2, 0], -1, 1))
    pitch = np.arctan2(m[2, 1], m[2, 2])
    roll = np.arctan2(m[1, 0], m[0, 0])
    return np.degrees([pitch, yaw, roll])


def head_rotation(fit: Similarity) -> np.ndarray:
    """Rotation (3, 3) of the head relative to the neutral (image axes: x right, y down, z away)."""
    return fit.rotation.T
