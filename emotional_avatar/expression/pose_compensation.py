"""Head-pose compensation of the features, learnt per user from the calibration frames.

Why: the features are measured after the landmarks are aligned to the neutral by a 3D similarity on rigid
points. That would remove a head turn exactly if FaceMesh's depth were right; it is a learnt guess, so
turning the head still moves the measures. On the avatar's session renders the estimated pitch and yaw
explain 50-85% of the spread of the brow, brow-gap, lid and eye-opening measures within one expression,
as much as a subtle expression moves them (bench/NOTES.md): a neutral face looking down reads as sad.

How: the calibration frames show the user's face at the head poses they held. Within each expression the
features' deviations from that expression's mean are regressed on the head's pitch and yaw (linear and
quadratic terms, ridge), and that pose part is subtracted from every frame before the SVC sees it.
- Class-centred, so the differences between expressions cannot leak into the pose coefficients.
- The ridge shrinks the fit towards "no correction" when the user held still (little spread to learn from).
- A frame turned further than any calibration frame is corrected as at the edge of the calibrated range:
  the quadratic is never extrapolated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError

#: the terms are in units of 10 degrees, so the ridge below means the same for every term
DEGREES_PER_UNIT = 10.0
#: ridge strength in those units: with 10 calibration frames per class turned by up to 10-20 degrees it shrinks
#: the fit by 5-15%; with a head held within +-2 degrees, by most of it. 2-5 scored alike on the renders.
RIDGE = 3.0
TERMS = ("pitch", "yaw", "pitch^2", "yaw^2", "pitch*yaw")


def pose_terms(head_pose: np.ndarray) -> np.ndarray:
    """(n, 5) regressors of head poses (n, 3) degrees (pitch, yaw, roll); roll is removed by the alignment."""
    pitch, yaw = (np.asarray(head_pose, dtype=np.float64)[:, :2] / DEGREES_PER_UNIT).T
    return np.column_stack([pitch, yaw, pitch * pitch, yaw * yaw, pitch * yaw])


@dataclass(frozen=True)
class PoseCompensation:
    """Subtracts the pose part of the features: ``apply(X, head_pose)``.

    coefficients : (5, n_features) per ``TERMS`` (per 10 degrees); low, high : (2,) the calibration's
    range of pitch and yaw (degrees), to which poses are clipped before the correction is computed.
    """

    coefficients: np.ndarray
    low: np.ndarray
    high: np.ndarray

    def apply(self, X: np.ndarray, head_pose: np.ndarray) -> np.ndarray:
        """Features (n, n_features) with the pose part of head poses (n, 3) removed."""
        pose = check_head_pose(head_pose, len(X)).copy()
        pose[:, :2] = np.clip(pose[:, :2], self.low, self.high)
        return np.asarray(X, dtype=np.float64) - pose_terms(pose) @ self.coefficients


def check_head_pose(head_pose, n: int) -> np.ndarray:
    """Validated (n, 3) finite head poses in degrees."""
    pose = np.asarray(head_pose, dtype=np.float64)
    if pose.shape != (n, 3) or not np.isfinite(pose).all():
        raise InvalidInputError(f"head poses must be (n, 3) finite angles in degrees (pitch, yaw, roll), one "
                                f"per frame ({n}), got {pose.shape}")
    return pose


def fit_pose_compensation(X: np.ndarray, y: np.ndarray, head_pose: np.ndarray,
                          ridge: float = RIDGE) -> PoseCompensation:
    """Ridge fit of the features' within-class deviations (X (n, n_features), labels y (n,)) on the pose terms."""
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y)
    pose = check_head_pose(head_pose, len(X))
    terms = pose_terms(pose)
    for label in np.unique(y):
        rows = y == label
        terms[rows] -= terms[rows].mean(axis=0)      # centred terms also cancel X's class means below
    coefficients = np.linalg.solve(terms.T @ terms + ridge * np.eye(len(TERMS)), terms.T @ X)
    return PoseCompensation(coefficients, pose[:, :2].min(axis=0), pose[:, :2].max(axis=0))
