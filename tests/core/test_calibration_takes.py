"""An honest calibration (issue 19): validated across takes, nested, balanced, nonsense refused."""

from __future__ import annotations

import numpy as np
import pytest

from emotional_avatar.expression import CLASSES
from emotional_avatar.expression.calibration import CalibrationRefused, calibrate, take_groups
from testdata import shared
from trackdata import SAD, landmarks, segment_labels


def test_take_groups_hold_out_whole_takes_in_rounds_or_parts_of_one_take():
    y = np.array(["neutral"] * 4 + ["happy"] * 4 + ["neutral"] * 2)
    takes = np.array([7, 7, 3, 3, 1, 1, 2, 2, 9, 9])
    groups, across = take_groups(y, takes)
    # takes are numbered in order of appearance within each class: neutral 7 -> 0, 3 -> 1, 9 -> 2
    assert across == "takes" and groups.tolist() == [0, 0, 1, 1, 0, 0, 1, 1, 2, 2]
    groups, across = take_groups(np.array(["sad"] * 6 + ["happy"] * 3), None, parts=3)
    assert across == "parts" and groups.tolist() == [0, 0, 1, 1, 2, 2, 0, 1, 2]


def test_the_wizard_refuses_five_stretches_of_one_crying_face(tmp_path):
    """The issue's case: the crying video, consecutive stretches labelled as five classes, in two takes."""
    from emotional_avatar.capture import open_source
    from emotional_avatar.live.wizard import CalibrationWizard

    wizard = CalibrationWizard(lambda: open_source(shared("video", SAD)), tmp_path / "nonsense.json", CLASSES,
                               frames_per_class=20, countdown=0.0, takes=2).start()
    wizard._thread.join(120)
    assert wizard.status.stage == "failed" and "refused" in wizard.status.message, wizard.status.message
    report = wizard.report
    assert report.across == "takes" and report.folds == 2
    assert report.balanced_accuracy < 0.35          # chance is 0.20: it learnt the time in the clip, nothing else
    assert not (tmp_path / "nonsense.json").exists()


def test_the_same_recording_for_every_class_is_refused_and_looks_alike():
    marks = landmarks(SAD)[248:308]
    frames = {c: marks for c in CLASSES}
    with pytest.raises(CalibrationRefused, match="refused") as refused:
        calibrate(frames, takes={c: np.repeat([0, 1], 30) for c in CLASSES})
    report = refused.value.report
    assert report.balanced_accuracy < 0.35 and ("neutral", "happy") in report.alike
    assert set(report.weak) >= set(CLASSES) - {report.classes[int(report.confusion.sum(axis=0).argmax())]}


def test_a_long_neutral_and_short_expressions_still_recognise_every_class():
    """Unbalanced material: 200 sad frames in two takes against 8 happy ones (the issue: the SVC said neutral)."""
    marks, labels = landmarks(SAD), segment_labels(SAD)
    happy = np.where(labels == "happy")[0]
    few = happy[[0, 40, 80, 120, 130, 160, 190, 215]]
    frames = {"neutral": marks[228:248], "sad": marks[0:200], "happy": marks[few]}
    takes = {"neutral": np.repeat([0, 1], 10), "sad": np.repeat([0, 1], 100), "happy": np.repeat([0, 1], 4)}
    classifier, report = calibrate(frames, takes=takes)
    assert report.across == "takes" and report.recall["happy"] >= 0.75, report.text()
    held_out = np.setdiff1d(happy, few)
    from emotional_avatar.expression.features import measure_frames

    X, pose = measure_frames(marks[held_out], classifier.neutral)
    said = np.array(CLASSES)[classifier.predict_proba(X, head_pose=pose).argmax(axis=1)]
    assert np.mean(said == "happy") >= 0.9
    # the same frames unbalanced (as before schema 5) tilt towards the long class
    from emotional_avatar.expression.calibration import UserClassifier

    plain = UserClassifier(classifier.neutral, classifier.X, classifier.y, head_pose=classifier.head_pose,
                           balanced=False)
    p_plain = plain.predict_proba(X, head_pose=pose)[:, CLASSES.index("happy")]
    p_balanced = classifier.predict_proba(X, head_pose=pose)[:, CLASSES.index("happy")]
    assert p_balanced.mean() > p_plain.mean()


def test_calibrate_refuses_copies_of_one_folder_for_every_class(tmp_path, capsys):
    """The same photos under five names (not the same path, so the path check cannot see it): refused."""
    import shutil

    import cv2

    from emotional_avatar.cli import main

    first = tmp_path / "neutral"
    first.mkdir()
    cap = cv2.VideoCapture(str(shared("video", SAD)))
    for i in range(248, 266):
        ok, bgr = cap.read() if cap.set(cv2.CAP_PROP_POS_FRAMES, i) else (False, None)
        assert ok
        if i % 3 == 0:
            cv2.imwrite(str(first / f"{i}.png"), bgr)
    cap.release()
    args = []
    for label in CLASSES:
        if label != "neutral":
            shutil.copytree(first, tmp_path / label)
        args += [f"--{label}", str(tmp_path / label)]
    out = tmp_path / "c.json"
    assert main(["calibrate", *args, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert "refused" in captured.err and "look alike" in captured.err and not out.exists()
    assert "balanced accuracy 0.2" in captured.out          # the report is printed before the refusal
