"""Head pose: similarity alignment of landmarks to a neutral on rigid points, and the head rotation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import indices as ix

RIGID = np.array(ix.RIGID)


@dataclass(frozen=True)
class Similarity:
    """x_ref ≈ scale * R @ x + t.  rotation (3, 3), scale float, translation (3,)."""

    rotation: np.ndarray
    scale: float
    translation: np.ndarray

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Transform points (n, 3)."""
        return self.scale * points @ self.rotation.T + self.translation


def umeyama(source: np.ndarray, target: np.ndarray) -> Similarity:
    """Least-squares similarity taking ``source`` (n, 3) onto ``target`` (n, 3) (Umeyama 1991)."""
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    s, t = source - mu_s, target - mu_t
    u, sigma, vt = np.linalg.svd(t.T @ s / len(source))
    d = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[-1] = -1.0                                  # a reflection is never a head pose
    rotation = u @ np.diag(d) @ vt
    scale = float((sigma * d).sum() / (s ** 2).sum(axis=1).mean())
    return Similarity(rotation, scale, mu_t - scale * rotation @ mu_s)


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
