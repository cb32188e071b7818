"""The expression network (face-api.js's FaceExpressionNet in numpy): weights, crop, and recognition on real faces."""

from __future__ import annotations

import csv
import json

import cv2
import numpy as np
import pytest

from emotional_avatar.appearance import NET_LABELS, ExpressionNet, NetworkClassifier, face_crop, pool_probabilities
from emotional_avatar.appearance.model import expression_net_paths
from emotional_avatar.appearance.expression_net import read_weights
from emotional_avatar.capture.images import read_rgb
from emotional_avatar.errors import AvatarError, MissingAssetError
from emotional_avatar.expression import CLASSES
from testdata import shared
from trackdata import SAD, SMILE, appearance_model, network_outputs, segment_labels, tracker

MUXSPACE = {"neutral": "neutral", "happiness": "happy", "surprise": "surprised", "anger": "angry",
            "sadness": "sad"}


def _face(path):
    rgb = read_rgb(path)
    result = tracker().process_image(rgb)
    assert result.face_found, path
    return rgb, result.landmarks


def test_weights_decode_to_the_manifest_shapes():
    manifest, weights = expression_net_paths()
    decoded = read_weights(manifest, weights)
    assert decoded["dense0/conv0/filters"].shape == (3, 3, 3, 32)
    assert decoded["dense3/conv3/pointwise_filter"].shape == (1, 1, 256, 256)
    assert decoded["fc/weights"].shape == (256, 7)
    assert all(v.dtype == np.float32 and np.isfinite(v).all() for v in decoded.values())


def test_a_truncated_or_incomplete_model_is_a_clear_error(tmp_path):
    manifest, weights = expression_net_paths()
    short = tmp_path / "short.bin"
    short.write_bytes(weights.read_bytes()[:-10])
    with pytest.raises(AvatarError, match="manifest describes"):
        read_weights(manifest, short)
    partial = json.loads(manifest.read_text())
    partial[0]["weights"] = [w for w in partial[0]["weights"] if not w["name"].startswith("fc/")]
    cut = tmp_path / "partial.json"
    cut.write_text(json.dumps(partial))
    blob = tmp_path / "partial.bin"
    blob.write_bytes(weights.read_bytes()[:-(256 * 7 + 4 * 7)])
    with pytest.raises(AvatarError, match="incomplete"):
        ExpressionNet.from_files(cut, blob)


def test_missing_model_files_name_the_setup_command(tmp_path):
    with pytest.raises(MissingAssetError, match="run set-up first"):
        expression_net_paths(tmp_path)


def test_the_crop_is_upright_and_the_answer_survives_head_roll():
    rgb, marks = _face(shared("faces", "labelled", "faceapi", "happy.jpg"))
    crop = face_crop(rgb, marks)
    assert crop.shape == (112, 112, 3) and crop.dtype == np.uint8
    model = appearance_model()
    upright = model.read(rgb, marks).probabilities
    h, w = rgb.shape[:2]
    turn = cv2.getRotationMatrix2D((w / 2, h / 2), 25, 1.0)
    rolled = cv2.warpAffine(rgb, turn, (w, h))
    _, rolled_marks = _face_in(rolled)
    again = model.read(rolled, rolled_marks).probabilities
    assert CLASSES[int(upright.argmax())] == CLASSES[int(again.argmax())] == "happy"
    assert np.abs(upright - again).max() < 0.15


def _face_in(rgb):
    result = tracker().process_image(rgb)
    assert result.face_found
    return rgb, result.landmarks


def test_pooling_keeps_probabilities_and_maps_fear_and_disgust():
    p = np.eye(len(NET_LABELS))
    pooled = pool_probabilities(p)
    assert np.allclose(pooled.sum(axis=1), 1)
    assert CLASSES[pooled[NET_LABELS.index("fearful")].argmax()] == "surprised"
    assert CLASSES[pooled[NET_LABELS.index("disgusted")].argmax()] == "angry"
    with pytest.raises(ValueError):
        NetworkClassifier().predict_proba(np.zeros((1, 24)))


def test_person_independent_on_the_labelled_in_the_wild_photos():
    """The issue's person-independent check: balanced accuracy >= 0.6 on muxspace (measured 0.79)."""
    folder = shared("faces", "labelled", "muxspace")
    rows = list(csv.DictReader(open(folder / "labels.csv")))
    model, truth, predicted = appearance_model(), [], []
    for row in rows:
        rgb = read_rgb(folder / "images" / row["image"])
        result = tracker().process_image(rgb)
        truth.append(MUXSPACE[row["emotion"]])
        predicted.append(CLASSES[int(model.read(rgb, result.landmarks).probabilities.argmax())]
                         if result.face_found else "none")
    truth, predicted = np.array(truth), np.array(predicted)
    recalls = [np.mean(predicted[truth == c] == c) for c in CLASSES]
    assert np.mean(recalls) >= 0.7, recalls
    assert min(recalls) >= 0.5, recalls


def test_person_independent_on_both_videos():
    for video, floor in ((SMILE, 0.9), (SAD, 0.8)):
        labels = segment_labels(video)
        keep = labels != "transition"
        predicted = np.array(CLASSES)[NetworkClassifier().predict_proba(None, network_outputs(video)).argmax(axis=1)]
        recalls = [np.mean(predicted[keep & (labels == c)] == c) for c in set(labels[keep])]
        assert np.mean(recalls) >= floor, (video, recalls)
