"""The analyze and calibrate commands end to end on the real videos and photos."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import cv2
import numpy as np

from testdata import shared
from emotional_avatar.cli import main
from emotional_avatar.expression import CLASSES
from emotional_avatar.expression.features import FEATURE_NAMES
from trackdata import ROOT, SAD, SMILE, segment_labels


def test_core_never_imports_bpy():
    code = ("import sys, emotional_avatar.capture, emotional_avatar.landmarks, emotional_avatar.expression.analyzer, "
            "emotional_avatar.expression.persist, emotional_avatar.cli.analyze; assert 'bpy' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_analyze_writes_every_frame(tmp_path):
    out, sheet = tmp_path / "result.json", tmp_path / "sheet.png"
    assert main(["analyze", "--video", str(shared("video", SMILE)), "--out", str(out),
                 "--contact-sheet", str(sheet), "--smooth"]) == 0
    doc = json.loads(out.read_text())
    frames = doc["frames"]
    assert len(frames) == 72 and doc["feature_names"] == list(FEATURE_NAMES)
    assert all(f["face_found"] for f in frames)
    assert np.array(frames[10]["landmarks"]).shape == (468, 3)
    assert set(frames[10]["probabilities"]) == set(CLASSES) and len(frames[10]["head_quaternion"]) == 4
    assert frames[30]["time"] == 1.0
    assert doc["classifier"] == "expression_network" and len(frames[10]["network"]) == 7
    assert all(0.0 <= f["visibility"] <= 1.0 and f["low_confidence"] is False for f in frames[1:])
    labels = segment_labels(SMILE)
    agree = np.mean([f["label"] == t for f, t in zip(frames, labels) if t in CLASSES])
    assert agree > 0.85
    image = cv2.imread(str(sheet))
    assert image is not None and image.shape[0] > 100


def test_analyze_missing_or_broken_video_is_a_one_line_error(tmp_path, capsys):
    assert main(["analyze", "--video", str(tmp_path / "none.mp4"), "--out", str(tmp_path / "r.json")]) == 2
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(shared("video", SMILE).read_bytes()[:50000])
    assert main(["analyze", "--video", str(broken), "--out", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert all(line.startswith("error: ") for line in err) and len(err) == 2


def _frames_to_folder(video, first, last, folder, step=2):
    folder.mkdir()
    cap = cv2.VideoCapture(str(shared("video", video)))
    for i in range(last + 1):
        ok, bgr = cap.read()
        if i >= first and (i - first) % step == 0:
            cv2.imwrite(str(folder / f"{i:04d}.png"), bgr)
    cap.release()
    return folder


def test_calibrate_then_analyze_with_the_calibration(tmp_path, capsys):
    # the woman's own frames for sad and happy; the shared data has no angry or surprised footage of
    # anyone, so those two classes come from posed photos (different people): the command is exercised
    # end to end, and the sad/happy recognition of the result is checked on her other frames
    photos = shared("faces", "labelled")
    angry, surprised = tmp_path / "angry", tmp_path / "surprised"
    angry.mkdir(), surprised.mkdir()
    for src, dst in ((photos / "faceapi" / "angry.jpg", angry), (photos / "pyfeat" / "angry.jpg", angry),
                     (photos / "faceapi" / "surprised.jpg", surprised),
                     (photos / "pyfeat" / "surprised.jpg", surprised)):
        shutil.copy(src, dst / f"{src.parent.name}.jpg")
        flipped = cv2.flip(cv2.imread(str(src)), 1)
        cv2.imwrite(str(dst / f"{src.parent.name}_flipped.png"), flipped)
    neutral = _frames_to_folder(SAD, 228, 247, tmp_path / "neutral")
    # sad and happy in two takes each (two folders): validated on the take left out
    sad = [_frames_to_folder(SAD, first, last, tmp_path / f"sad{first}", step=6) for first, last in ((0, 113),
                                                                                                  (114, 227))]
    happy = [_frames_to_folder(SAD, first, last, tmp_path / f"happy{first}", step=6) for first, last in ((248, 359),
                                                                                                      (360, 471))]
    out = tmp_path / "c.json"
    code = main(["calibrate", "--neutral", str(neutral), "--happy", *map(str, happy), "--angry", str(angry),
                 "--surprised", str(surprised), "--sad", *map(str, sad), "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "balanced accuracy" in text and "recall" in text and "sad        38 frames with a face in 2 take(s)" in text
    doc = json.loads(out.read_text())
    assert doc["report"]["classes"] == list(CLASSES)
    assert doc["appearance"]["shape"] == [len(doc["labels"]), 7], "the expression network is trained on by default"
    result = tmp_path / "r.json"
    assert main(["analyze", "--video", str(shared("video", SAD)), "--calibration", str(out),
                 "--out", str(result)]) == 0
    frames = json.loads(result.read_text())["frames"]
    labels = segment_labels(SAD)
    test = [i for i in range(len(frames)) if labels[i] in ("sad", "happy") and i % 6 == 3]   # not calibrated on
    recall = {c: np.mean([frames[i]["raw_label"] == c for i in test if labels[i] == c]) for c in ("sad", "happy")}
    assert min(recall.values()) > 0.8, recall


def test_one_crop_switch_for_analyze_and_calibrate(tmp_path):
    """--one-crop tracks with one FaceMesh pass: analyze's points move by a fraction of a pixel, and a
    calibration recorded so keeps the setting in its file."""
    two, one = tmp_path / "two.json", tmp_path / "one.json"
    video = str(shared("video", SMILE))
    assert main(["analyze", "--video", video, "--max-frames", "8", "--out", str(two)]) == 0
    assert main(["analyze", "--video", video, "--max-frames", "8", "--out", str(one), "--one-crop"]) == 0
    a, b = (np.array([f["landmarks"] for f in json.loads(p.read_text())["frames"]]) for p in (two, one))
    moved = np.linalg.norm(a[..., :2] - b[..., :2], axis=-1)
    assert 0.05 < moved.mean() < 3.0, moved.mean()

    photos = shared("faces", "labelled")
    folders = {}
    for label in ("angry", "surprised"):
        folders[label] = tmp_path / label
        folders[label].mkdir()
        for source in ("faceapi", "pyfeat"):
            photo = photos / source / f"{label}.jpg"
            shutil.copy(photo, folders[label] / f"{source}.jpg")
            cv2.imwrite(str(folders[label] / f"{source}_flipped.png"), cv2.flip(cv2.imread(str(photo)), 1))
    folders["neutral"] = _frames_to_folder(SAD, 228, 247, tmp_path / "neutral", step=4)
    folders["sad"] = _frames_to_folder(SAD, 0, 227, tmp_path / "sad", step=38)
    folders["happy"] = _frames_to_folder(SAD, 248, 471, tmp_path / "happy", step=38)
    out = tmp_path / "c.json"
    assert main(["calibrate", *[a for label in CLASSES for a in (f"--{label}", str(folders[label]))],
                 "--out", str(out), "--one-crop", "--geometry-only"]) == 0
    doc = json.loads(out.read_text())
    assert doc["crop_shifts"] == [0.0] and "appearance" not in doc     # --geometry-only: no network output
