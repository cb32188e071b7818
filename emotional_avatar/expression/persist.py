"""Saving and loading a per-user calibration as validated JSON (no pickle).

Choice: store the training feature vectors and refit the SVC on load, instead of storing libsvm's
support vectors, dual coefficients and Platt parameters. Refitting a few hundred 24-dimensional
vectors takes milliseconds and is deterministic (fixed seed), the file stays readable and independent
of scikit-learn's private attributes (which change between versions), and nothing executable is
stored. Schema 2 adds the expression network's probabilities of the same frames ("appearance");
schema 1 files (geometry only) still load, as geometry-only models. Schema 3 adds the tracker's crop
setting ("crop_shifts"); older files were recorded with one crop and load with ``(0.0,)``, so live mode
tracks the way their frames were tracked. Schema 4 adds each frame's head pose ("head_pose"), from
which the pose compensation is refitted; older files load without it, as they were made. Schema 5 fits
with balanced class weights and divides the class sizes out of the probabilities (``svc.balanced``);
older files load unbalanced, as they were made, and its report holds the balanced accuracy across
takes. To catch a
scikit-learn whose libsvm gives a different model, the file also keeps the decision values of a few
training frames; a reload that differs beyond a tolerance raises.
"""

from __future__ import annotations

import json

import numpy as np

from ..errors import InvalidInputError
from ..files import read_json, write_text
from ..landmarks.tracker import ONE_CROP
from . import CLASSES
from .calibration import N_APPEARANCE, SVC_PARAMS, UserClassifier
from .features import FEATURE_NAMES, make_neutral

SCHEMA = 5
READABLE_SCHEMAS = (1, 2, 3, 4, 5)
SINGLE_CROP = ONE_CROP    # how every file before schema 3 was tracked
MAX_CROP_SHIFT = 0.25     # a crop moved further than a quarter of its side loses the face
KIND = "emotional_avatar.calibration"
N_CHECK = 8          # training frames whose decision values are stored to verify the refit
CHECK_TOLERANCE = 1e-4
MAX_ROWS = 100_000   # frames in a calibration (5 expressions x 300 by default)
MAX_MAGNITUDE = 1e6  # landmarks are pixels, features ratios: anything larger is a damaged file
MAX_C = 1e6


def _array(a: np.ndarray) -> dict:
    a = np.asarray(a, dtype=np.float64)
    return {"dtype": "float64", "shape": list(a.shape), "data": a.ravel().tolist()}


def _read_array(doc, shape_tail: tuple, what: str, ndim: int | None = None) -> np.ndarray:
    """A stored array: a flat list of numbers of ``shape``, ending in ``shape_tail`` (``ndim`` dimensions
    when given, else one more than the tail), finite, bounded in size and magnitude."""
    ndim = len(shape_tail) + 1 if ndim is None else ndim
    if not isinstance(doc, dict) or not isinstance(doc.get("shape"), list) or not isinstance(doc.get("data"), list):
        raise InvalidInputError(f"calibration file: '{what}' is not an array ({{'shape': [...], 'data': [...]}})")
    shape = doc["shape"]
    if (len(shape) != ndim or not all(type(s) is int and 0 <= s <= MAX_ROWS for s in shape)
            or tuple(shape[ndim - len(shape_tail):]) != shape_tail):
        raise InvalidInputError(f"calibration file: '{what}' has shape {str(shape)[:80]}, expected "
                                f"{ndim} dimensions ending in {shape_tail}, at most {MAX_ROWS} rows")
    if not all(type(v) in (int, float) for v in doc["data"]):
        raise InvalidInputError(f"calibration file: '{what}' must hold numbers only")
    try:
        a = np.asarray(doc["data"], dtype=np.float64).reshape(shape)
    except (ValueError, OverflowError) as exc:
        raise InvalidInputError(f"calibration file: '{what}' has {len(doc['data'])} values, "
                                f"not shape {shape}") from None
    if not np.isfinite(a).all() or np.abs(a).max(initial=0.0) > MAX_MAGNITUDE:
        raise InvalidInputError(f"calibration file: '{what}' holds values that are not finite or beyond "
                                f"+-{MAX_MAGNITUDE:g}")
    return a


def to_json(classifier: UserClassifier, report=None) -> dict:
    """The calibration as a JSON-ready dict."""
    rows = slice(None, None, max(1, len(classifier.X) // N_CHECK))
    check = classifier.X[rows][:N_CHECK]
    check_appearance = None if classifier.appearance is None else classifier.appearance[rows][:N_CHECK]
    check_pose = None if classifier.head_pose is None else classifier.head_pose[rows][:N_CHECK]
    doc = {
        "schema": SCHEMA, "kind": KIND,
        "feature_names": list(FEATURE_NAMES), "classes": list(CLASSES),
        "svc": {**SVC_PARAMS, "C": classifier.C, "balanced": classifier.balanced},
        "crop_shifts": list(classifier.crop_shifts),
        "neutral_landmarks": _array(classifier.neutral.landmarks),
        "features": _array(classifier.X), "labels": [str(v) for v in classifier.y],
        "check": {"features": _array(check),
                  "decision": _array(classifier.decision_function(check, check_appearance, check_pose))},
    }
    if classifier.appearance is not None:
        doc["appearance"] = _array(classifier.appearance)
        doc["check"]["appearance"] = _array(check_appearance)
    if classifier.head_pose is not None:
        doc["head_pose"] = _array(classifier.head_pose)
        doc["check"]["head_pose"] = _array(check_pose)
    if report is not None:
        doc["report"] = {"accuracy": report.accuracy, "balanced_accuracy": report.balanced_accuracy,
                         "across": report.across, "recall": report.recall, "folds": report.folds,
                         "classes": list(report.classes), "confusion": report.confusion.tolist(),
                         "weak": list(report.weak), "alike": [list(pair) for pair in report.alike]}
    return doc


def from_json(doc: dict) -> UserClassifier:
    """Validate a calibration dict and rebuild the classifier (refit, then verify against stored values)."""
    if not isinstance(doc, dict) or doc.get("kind") != KIND:
        raise InvalidInputError("not a calibration file (missing kind 'emotional_avatar.calibration')")
    if type(doc.get("schema")) is not int or doc["schema"] not in READABLE_SCHEMAS:
        raise InvalidInputError(f"calibration schema {doc.get('schema')!r} is not supported "
                                f"(this version reads {list(READABLE_SCHEMAS)})")
    if doc.get("feature_names") != list(FEATURE_NAMES):
        raise InvalidInputError("calibration was made with different features; calibrate again")
    n = len(FEATURE_NAMES)
    neutral = make_neutral(_read_array(doc.get("neutral_landmarks"), (468, 3), "neutral_landmarks", ndim=2))
    X = _read_array(doc.get("features"), (n,), "features")
    labels = doc.get("labels")
    if (not isinstance(labels, list) or len(labels) != len(X)
            or not all(isinstance(label, str) and label in CLASSES for label in labels)):
        raise InvalidInputError(f"calibration file: 'labels' must list one label per feature row, each one of "
                                f"{list(CLASSES)}")
    svc = doc.get("svc")
    C = svc.get("C") if isinstance(svc, dict) else None
    if type(C) not in (int, float) or not 0 < C <= MAX_C:                 # NaN and Infinity fail the range
        raise InvalidInputError(f"calibration file: 'svc' must give the SVC's C (a number in (0, {MAX_C:g}])")
    balanced = svc.get("balanced", False) if doc["schema"] >= 5 else False
    if type(balanced) is not bool:
        raise InvalidInputError("calibration file: 'svc.balanced' must be true or false")
    appearance = None
    if doc.get("appearance") is not None:
        appearance = _read_array(doc["appearance"], (N_APPEARANCE,), "appearance")
        if len(appearance) != len(X):
            raise InvalidInputError("calibration file: 'appearance' must have one row per feature row")
    head_pose = None
    if doc.get("head_pose") is not None:
        head_pose = _read_array(doc["head_pose"], (3,), "head_pose")
        if len(head_pose) != len(X):
            raise InvalidInputError("calibration file: 'head_pose' must have one row per feature row")
    classifier = UserClassifier(neutral, X, np.array(labels, dtype=str), C=C, appearance=appearance,
                                crop_shifts=_crop_shifts(doc), head_pose=head_pose, balanced=balanced)
    check = doc.get("check")
    if check is not None and not isinstance(check, dict):
        raise InvalidInputError("calibration file: 'check' must be an object")
    if check is not None:
        features = _read_array(check.get("features"), (n,), "check.features")
        check_appearance = check_pose = None
        if appearance is not None:
            check_appearance = _read_array(check.get("appearance"), (N_APPEARANCE,), "check.appearance")
        if head_pose is not None:
            check_pose = _read_array(check.get("head_pose"), (3,), "check.head_pose")
        again = classifier.decision_function(features, check_appearance, check_pose)
        stored = _read_array(check.get("decision"), again.shape[1:], "check.decision", again.ndim)
        if stored.shape != again.shape or np.abs(stored - again).max(initial=0.0) > CHECK_TOLERANCE:
            raise InvalidInputError("calibration does not reproduce with this scikit-learn version; calibrate again")
    return classifier


def _crop_shifts(doc: dict) -> tuple[float, ...]:
    if doc["schema"] < 3:
        return SINGLE_CROP
    shifts = doc.get("crop_shifts")
    ok = (isinstance(shifts, list) and 1 <= len(shifts) <= 8
          and all(type(v) in (int, float) and abs(v) <= MAX_CROP_SHIFT
                  for v in shifts))
    if not ok:
        raise InvalidInputError(f"calibration file: 'crop_shifts' must list 1-8 numbers within "
                                f"+-{MAX_CROP_SHIFT}, got {shifts!r}")
    return tuple(float(v) for v in shifts)


def save(classifier: UserClassifier, path, report=None, inputs=()) -> None:
    """Write the calibration to ``path`` as JSON, atomically (``files.write_text``; never over ``inputs``)."""
    write_text(path, json.dumps(to_json(classifier, report)), inputs, "calibration")


def load(path) -> UserClassifier:
    """Read and validate a calibration JSON file."""
    return from_json(read_json(path, "calibration file"))
