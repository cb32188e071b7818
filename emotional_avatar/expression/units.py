"""Action-unit measures: the named features pooled into one value per action unit.

Left and right sides are averaged (and the inner/mid brow points taken together), which halves the landmark
noise and keeps an AU that several correlated points see from being counted several times. Both the
person-independent rules and the per-user SVC work on these measures.
"""

from __future__ import annotations

import numpy as np

from .features import FEATURE_NAMES

# AU measure -> the features averaged into it
AU_MEASURES = {
    "AU1_inner_brow": ("inner_brow_raise_r", "inner_brow_raise_l"),
    "AU2_outer_brow": ("outer_brow_raise_r", "outer_brow_raise_l"),
    "AU1+2/4_mid_brow": ("mid_brow_raise_r", "mid_brow_raise_l"),
    "AU4_brow_gap": ("brow_gap",),
    "AU5/7_eye_open": ("eye_open_r", "eye_open_l"),
    "AU7_lower_lid": ("lower_lid_raise_r", "lower_lid_raise_l"),
    "AU6_cheek": ("cheek_to_eye_r", "cheek_to_eye_l"),
    "AU9_nose": ("nose_wing_to_eye_r", "nose_wing_to_eye_l"),
    "AU10_upper_lip": ("upper_lip_to_nose",),
    "AU12/15_lip_corner": ("lip_corner_up_r", "lip_corner_up_l"),
    "AU20_mouth_width": ("mouth_width",),
    "AU23/24_lip_thickness": ("lip_thickness_upper", "lip_thickness_lower"),
    "AU25_mouth_open": ("mouth_open",),
    "AU26_jaw": ("jaw_drop",),
    "AU17_chin": ("chin_raise",),
}
AU_NAMES = tuple(AU_MEASURES)


def au_matrix() -> np.ndarray:
    """(n_features, n_au) averaging matrix from named features to AU measures."""
    index = {name: i for i, name in enumerate(FEATURE_NAMES)}
    m = np.zeros((len(FEATURE_NAMES), len(AU_NAMES)))
    for j, au in enumerate(AU_NAMES):
        for name in AU_MEASURES[au]:
            m[index[name], j] = 1.0 / len(AU_MEASURES[au])
    return m


def to_au(X: np.ndarray) -> np.ndarray:
    """AU measures (n, n_au) in ``AU_NAMES`` order from named features (n, n_features)."""
    return np.atleast_2d(np.asarray(X, dtype=np.float64)) @ _MATRIX


_MATRIX = au_matrix()
