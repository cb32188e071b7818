"""Head-pose compensation of the per-user features, on the real crying/laughing video (her head moves:
she looks up in the sad half and tilts it laughing)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from emotional_avatar.errors import InvalidInputError
from emotional_avatar.expression.calibration import calibrate
from emotional_avatar.expression.features import make_neutral, measure_frames
from emotional_avatar.expression.persist import from_json, to_json
from emotional_avatar.expression.pose_compensation import TERMS, fit_pose_compensation, pose_terms
from trackdata import SAD, landmarks, segment_labels


def _her_frames():
    marks = landmarks(SAD)
    neutral = make_neutral(marks[228:248])
    X, head_pose = measure_frames(marks, neutral)
    labels = segment_labels(SAD).astype(str)
    keep = labels != "transition"
    return neutral, X[keep], labels[keep], head_pose[keep]


def test_her_head_really_moves():
    _, _, _, head_pose = _her_frames()
    spread = head_pose.max(axis=0) - head_pose.min(axis=0)
    assert spread[0] > 10 and spread[1] > 5, spread          # pitch and yaw ranges, degrees


def test_a_known_pose_leak_is_recovered_and_expressions_are_not_taken_for_pose():
    _, X, y, head_pose = _her_frames()
    leak = np.random.default_rng(0).normal(0, 0.01, (len(TERMS), X.shape[1]))
    base = fit_pose_compensation(X, y, head_pose, ridge=0.0).coefficients
    leaky = fit_pose_compensation(X + pose_terms(head_pose) @ leak, y, head_pose, ridge=0.0).coefficients
    assert np.allclose(leaky - base, leak, atol=1e-9)
    # a class-wide offset (what an expression is) moves no coefficient: the fit is within each class
    shifted = X + np.where(y[:, None] == "happy", 0.05, 0.0)
    assert np.allclose(fit_pose_compensation(shifted, y, head_pose).coefficients,
                       fit_pose_compensation(X, y, head_pose).coefficients, atol=1e-12)


def test_the_correction_is_not_extrapolated_and_shrinks_for_a_still_head():
    _, X, y, head_pose = _her_frames()
    fit = fit_pose_compensation(X, y, head_pose)
    far = head_pose[:3].copy()
    far[:, 1] = fit.high[1] + 40.0                             # turned 40 degrees past the calibration
    edge = far.copy()
    edge[:, 1] = fit.high[1]
    assert np.allclose(fit.apply(X[:3], far), fit.apply(X[:3], edge))
    # the same frames as if she had held her head within a tenth of the range: the ridge keeps most of
    # the correction away, rather than reading noise as a pose effect
    still = fit_pose_compensation(X, y, head_pose * 0.1)
    moved = np.abs(pose_terms(head_pose * 0.1) @ still.coefficients).mean()
    assert moved < 0.5 * np.abs(pose_terms(head_pose) @ fit.coefficients).mean()
    with pytest.raises(InvalidInputError, match="head poses"):
        fit.apply(X[:3], head_pose[:2])


def test_a_calibration_compensates_the_pose_and_keeps_it_in_its_file():
    marks = landmarks(SAD)
    labels = segment_labels(SAD).astype(str)
    frames = {"neutral": marks[228:248], "sad": marks[0:228:4], "happy": marks[248:472:4]}
    classifier, report = calibrate(frames)
    # one recording per class: validated across three consecutive parts of each, nested (measured 0.92)
    assert classifier.uses_head_pose and report.balanced_accuracy >= 0.85
    X, head_pose = measure_frames(marks[labels == "happy"], classifier.neutral)
    with pytest.raises(InvalidInputError, match="head pose"):
        classifier.predict_proba(X)
    p = classifier.predict_proba(X, head_pose=head_pose)
    assert np.mean(p.argmax(axis=1) == 1) > 0.95                  # CLASSES[1] is happy
    doc = json.loads(json.dumps(to_json(classifier)))
    assert doc["schema"] == 5 and doc["head_pose"]["shape"] == [len(classifier.X), 3]
    again = from_json(doc)
    assert np.allclose(again.predict_proba(X, head_pose=head_pose), p, atol=1e-9)
    tampered = json.loads(json.dumps(doc))
    tampered["head_pose"]["data"][1] += 15.0
    with pytest.raises(InvalidInputError, match="reproduce"):
        from_json(tampered)
    # a file from before schema 4 has no poses: it loads without compensation, as it was made
    old = {k: v for k, v in doc.items() if k != "head_pose"}
    old = {**old, "schema": 3, "check": {k: v for k, v in doc["check"].items() if k != "head_pose"}}
    old.pop("check")
    legacy = from_json(old)
    assert not legacy.uses_head_pose and legacy.predict_proba(X).shape == (len(X), 5)


def test_the_analyzer_passes_the_head_pose_to_a_compensated_calibration():
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from testdata import shared
    from trackdata import tracker

    marks = landmarks(SAD)
    classifier, _ = calibrate({"neutral": marks[228:248], "sad": marks[0:228:4], "happy": marks[248:472:4]})
    analyzer = ExpressionAnalyzer(tracker=tracker(), classifier=classifier, visibility=False)
    tracker().reset()
    out = [analyzer.analyze(f.rgb, f.time, f.index) for _, f in zip(range(420), VideoSource(shared("video", SAD)))]
    tracker().reset()
    assert [r.raw_label for r in out[400:420]] == ["happy"] * 20
