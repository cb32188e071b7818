"""Person-independent expression classifier: FACS/EMFACS prototypes on the named features.

Why rules and not a trained model: the only labelled faces at hand (../shared) are test data that may
not ship, and no permissively licensed expression set is available to the build; the photos stay an
honest test set this way. Each class is a prototype displacement from the neutral, built from the
EMFACS action-unit combinations (happy AU6+12, surprise AU1+2+5+26, anger AU4+5+7+23, sadness
AU1+4+15+17), with sizes in eye-span units guided by what renders and real faces show (DESIGN.md:
smile corners ~+0.06, width ~+0.11; surprise opening ~+0.26; brows move less than the mouth). A frame
is scored by a Gaussian distance to each prototype; features a class does not constrain get a wide
tolerance for that class (a smile may be open or closed).
"""

from __future__ import annotations

import numpy as np

from . import CLASSES
from .features import FEATURE_NAMES

# typical spread of a feature between people and frames (eye-span units): brows and lids move little,
# the lips and the jaw a lot, so one tolerance for all would let the mouth drown the brows
GROUP_SIGMA = (("brow", 0.015), ("eye_open", 0.012), ("lid", 0.02), ("cheek", 0.015), ("nose", 0.018),
               ("lip_thickness", 0.006), ("upper_lip", 0.01), ("lip_corner", 0.028), ("mouth_width", 0.05),
               ("mouth_open", 0.04), ("jaw", 0.035), ("chin", 0.03))
FREE_FACTOR = 5.0     # a feature the class leaves free gets this many times its usual tolerance

# class -> {feature: expected displacement}; features absent here are expected at 0 with SIGMA
PROTOTYPES = {
    "neutral": {},
    "happy": {"lip_corner_up_r": 0.05, "lip_corner_up_l": 0.05, "mouth_width": 0.12,
              "cheek_to_eye_r": -0.015, "cheek_to_eye_l": -0.015, "eye_open_r": -0.015, "eye_open_l": -0.015,
              "nose_wing_to_eye_r": -0.02, "nose_wing_to_eye_l": -0.02},
    "surprised": {"inner_brow_raise_r": 0.03, "inner_brow_raise_l": 0.03, "outer_brow_raise_r": 0.03,
                  "outer_brow_raise_l": 0.03, "mid_brow_raise_r": 0.03, "mid_brow_raise_l": 0.03,
                  "eye_open_r": 0.015, "eye_open_l": 0.015, "mouth_open": 0.12, "jaw_drop": 0.06,
                  "chin_raise": -0.06, "mouth_width": -0.02},
    "angry": {"brow_gap": -0.02, "inner_brow_raise_r": -0.02, "inner_brow_raise_l": -0.02,
              "mid_brow_raise_r": -0.02, "mid_brow_raise_l": -0.02, "eye_open_r": -0.01, "eye_open_l": -0.01,
              "lip_thickness_upper": -0.006, "lip_thickness_lower": -0.006, "chin_raise": -0.02},
    "sad": {"inner_brow_raise_r": 0.015, "inner_brow_raise_l": 0.015, "brow_gap": -0.01,
            "lip_corner_up_r": -0.025, "lip_corner_up_l": -0.025, "chin_raise": -0.02, "eye_open_r": -0.01,
            "eye_open_l": -0.01},
}
# features each class leaves free (their value does not speak for or against it)
FREE = {
    "neutral": (),
    "happy": ("mouth_open", "jaw_drop", "upper_lip_to_nose", "lip_thickness_upper", "lip_thickness_lower",
              "chin_raise", "lower_lid_raise_r", "lower_lid_raise_l"),
    "surprised": ("lip_thickness_upper", "lip_thickness_lower", "chin_raise", "lip_corner_up_r", "lip_corner_up_l"),
    "angry": ("mouth_open", "jaw_drop", "mouth_width", "nose_wing_to_eye_r", "nose_wing_to_eye_l", "upper_lip_to_nose",
              "lower_lid_raise_r", "lower_lid_raise_l", "cheek_to_eye_r", "cheek_to_eye_l"),
    "sad": ("mouth_width", "mouth_open", "jaw_drop", "lip_thickness_upper", "lip_thickness_lower",
            "outer_brow_raise_r", "outer_brow_raise_l", "mid_brow_raise_r", "mid_brow_raise_l"),
}


def _tables() -> tuple[np.ndarray, np.ndarray]:
    index = {name: i for i, name in enumerate(FEATURE_NAMES)}
    means = np.zeros((len(CLASSES), len(FEATURE_NAMES)))
    sigma = np.array([next(v for key, v in GROUP_SIGMA if key in name) for name in FEATURE_NAMES])
    sigmas = np.tile(sigma, (len(CLASSES), 1))
    for k, label in enumerate(CLASSES):
        for name, value in PROTOTYPES[label].items():
            means[k, index[name]] = value
        for name in FREE[label]:
            sigmas[k, index[name]] *= FREE_FACTOR
    return means, sigmas


class PrototypeClassifier:
    """Scores the five classes from one frame's features (relative to a single neutral frame).

    ``temperature`` > 1 flattens the probabilities (less confident), < 1 sharpens them.
    """

    classes_ = CLASSES

    def __init__(self, temperature: float = 1.0):
        self.temperature = temperature
        self.means_, self.sigmas_ = _tables()

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Class probabilities (n, 5) in ``CLASSES`` order for features X (n, n_features)."""
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        z = (X[:, None, :] - self.means_[None]) / self.sigmas_[None]
        # no Gaussian normalising constant: it would charge a class for every feature it leaves free,
        # so that free features would count against it instead of not counting
        log_like = (-0.5 * (z ** 2).sum(axis=2)) / self.temperature
        log_like -= log_like.max(axis=1, keepdims=True)
        p = np.exp(log_like)
        return p / p.sum(axis=1, keepdims=True)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Most likely class name per row."""
        return np.array(CLASSES)[self.predict_proba(X).argmax(axis=1)]
