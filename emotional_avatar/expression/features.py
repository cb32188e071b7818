"""FACS-inspired distance features (Cho et al. 2015, Fig. 3), each relative to the user's neutral.

Every feature is a distance (or a signed height along the face's up axis) between FaceMesh points,
measured after the head pose is removed (landmarks aligned to the neutral on rigid points), minus the
same measure on the neutral, divided by the neutral's outer-eye-corner distance (face size). So 0 means
"as in the neutral", and +0.05 means "5% of the eye span longer".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..landmarks import indices as ix
from ..landmarks.pose import Similarity, align_to_neutral, head_rotation, to_euler_degrees

# (name, action units, kind, points): kind "dist" = Euclidean distance between two points,
# "up" = height of point a above point b along the neutral face's up axis (forehead minus chin)
FEATURES = (
    ("inner_brow_raise_r", "AU1", "dist", (ix.RIGHT_BROW_INNER, ix.RIGHT_EYE_INNER)),
    ("inner_brow_raise_l", "AU1", "dist", (ix.LEFT_BROW_INNER, ix.LEFT_EYE_INNER)),
    ("outer_brow_raise_r", "AU2", "dist", (ix.RIGHT_BROW_OUTER, ix.RIGHT_EYE_OUTER)),
    ("outer_brow_raise_l", "AU2", "dist", (ix.LEFT_BROW_OUTER, ix.LEFT_EYE_OUTER)),
    ("mid_brow_raise_r", "AU1+2/AU4", "dist", (ix.RIGHT_BROW_MID, ix.RIGHT_EYE_UPPER)),
    ("mid_brow_raise_l", "AU1+2/AU4", "dist", (ix.LEFT_BROW_MID, ix.LEFT_EYE_UPPER)),
    ("brow_gap", "AU4", "dist", (ix.RIGHT_BROW_INNER, ix.LEFT_BROW_INNER)),
    ("eye_open_r", "AU5/AU7/AU43", "dist", (ix.RIGHT_EYE_UPPER, ix.RIGHT_EYE_LOWER)),
    ("eye_open_l", "AU5/AU7/AU43", "dist", (ix.LEFT_EYE_UPPER, ix.LEFT_EYE_LOWER)),
    ("lower_lid_raise_r", "AU7", "up", (ix.RIGHT_EYE_LOWER, ix.NOSE_TIP)),
    ("lower_lid_raise_l", "AU7", "up", (ix.LEFT_EYE_LOWER, ix.NOSE_TIP)),
    ("cheek_to_eye_r", "AU6", "dist", (ix.RIGHT_CHEEK, ix.RIGHT_EYE_LOWER)),
    ("cheek_to_eye_l", "AU6", "dist", (ix.LEFT_CHEEK, ix.LEFT_EYE_LOWER)),
    ("nose_wing_to_eye_r", "AU9", "dist", (ix.RIGHT_NOSE_WING, ix.RIGHT_EYE_INNER)),
    ("nose_wing_to_eye_l", "AU9", "dist", (ix.LEFT_NOSE_WING, ix.LEFT_EYE_INNER)),
    ("upper_lip_to_nose", "AU10", "dist", (ix.UPPER_LIP_OUTER, ix.NOSE_BOTTOM)),
    ("lip_corner_up_r", "AU12+/AU15-", "up", (ix.MOUTH_RIGHT, ix.NOSE_TIP)),
    ("lip_corner_up_l", "AU12+/AU15-", "up", (ix.MOUTH_LEFT, ix.NOSE_TIP)),
    ("mouth_width", "AU20/AU12", "dist", (ix.MOUTH_RIGHT, ix.MOUTH_LEFT)),
    ("lip_thickness_upper", "AU23/AU24", "dist", (ix.UPPER_LIP_OUTER, ix.UPPER_LIP_INNER)),
    ("lip_thickness_lower", "AU23/AU24", "dist", (ix.LOWER_LIP_INNER, ix.LOWER_LIP_OUTER)),
    ("mouth_open", "AU25", "dist", (ix.UPPER_LIP_INNER, ix.LOWER_LIP_INNER)),
    ("jaw_drop", "AU26/AU27", "dist", (ix.NOSE_TIP, ix.CHIN)),
    ("chin_raise", "AU17", "dist", (ix.LOWER_LIP_OUTER, ix.CHIN)),
)
FEATURE_NAMES = tuple(f[0] for f in FEATURES)
_A = np.array([f[3][0] for f in FEATURES])
_B = np.array([f[3][1] for f in FEATURES])
_IS_UP = np.array([f[2] == "up" for f in FEATURES])


@dataclass(frozen=True)
class Neutral:
    """The user's neutral face: landmarks (468, 3), its up axis (3,), face size and raw measures (n_features,)."""

    landmarks: np.ndarray
    up: np.ndarray
    size: float
    measures: np.ndarray


def _measures(points: np.ndarray, up: np.ndarray) -> np.ndarray:
    diff = points[_A] - points[_B]
    return np.where(_IS_UP, diff @ up, np.linalg.norm(diff, axis=1))   # up already points to the forehead


def _up_axis(landmarks: np.ndarray) -> np.ndarray:
    up = landmarks[ix.FOREHEAD] - landmarks[ix.CHIN]
    return up / np.linalg.norm(up)


def make_neutral(landmarks: np.ndarray) -> Neutral:
    """Neutral reference from one neutral frame (468, 3), or the mean of several (n, 468, 3)."""
    landmarks = np.asarray(landmarks, dtype=np.float64)
    if landmarks.ndim == 3:
        # align every frame to the first before averaging, so head motion does not blur the mean
        first = landmarks[0]
        landmarks = np.mean([align_to_neutral(frame, first)[0] for frame in landmarks], axis=0)
    if landmarks.shape != (468, 3) or not np.isfinite(landmarks).all():
        raise InvalidInputError(f"neutral landmarks must be (468, 3) finite values, got {landmarks.shape}")
    size = float(np.linalg.norm(landmarks[ix.RIGHT_EYE_OUTER] - landmarks[ix.LEFT_EYE_OUTER]))
    if size <= 0:
        raise InvalidInputError("neutral face has zero size")
    up = _up_axis(landmarks)
    return Neutral(landmarks, up, size, _measures(landmarks, up))


def features(landmarks: np.ndarray, neutral: Neutral) -> tuple[np.ndarray, Similarity]:
    """Named features (n_features,) of one frame's landmarks (468, 3), and the head-pose fit.

    See ``FEATURE_NAMES`` for the order.
    """
    aligned, fit = align_to_neutral(landmarks, neutral.landmarks)
    return (_measures(aligned, neutral.up) - neutral.measures) / neutral.size, fit


def measure_frames(landmarks: np.ndarray, neutral: Neutral) -> tuple[np.ndarray, np.ndarray]:
    """Features (n, n_features) and head poses (n, 3) degrees (pitch, yaw, roll) of frames (n, 468, 3)."""
    measured = [features(frame, neutral) for frame in np.asarray(landmarks, dtype=np.float64)]
    X = np.array([values for values, _ in measured]).reshape(-1, len(FEATURE_NAMES))
    head_pose = np.array([to_euler_degrees(head_rotation(fit)) for _, fit in measured]).reshape(-1, 3)
    return X, head_pose


def as_dict(values: np.ndarray) -> dict[str, float]:
    """Feature vector as {name: value} (for JSON output)."""
    return {name: float(v) for name, v in zip(FEATURE_NAMES, values)}
