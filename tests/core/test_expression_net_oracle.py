"""Our FaceExpressionNet against face-api.js's own forward pass (tests/oracle), on real face crops.

network.py rebuilds the network (dequantisation in numpy; padding, dense blocks and pooling as an ONNX graph
run by cv2.dnn); the oracle runs
face-api's JavaScript on tfjs's CPU backend with the same weight files, the way libigl checks our Laplacian.
Node.js and npm are required: a missing oracle fails, it never skips.
"""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from emotional_avatar.appearance.crop import face_crop
from emotional_avatar.appearance.model import expression_net_paths
from emotional_avatar.appearance.expression_net import INPUT_SIZE, ExpressionNet
from emotional_avatar.capture.images import read_rgb
from emotional_avatar.landmarks import FaceTracker
from testdata import ROOT, shared

ORACLE = ROOT / "tests" / "oracle"
#: 12 real faces: posed stock portraits (colour), py-feat's portraits, in-the-wild grey news photos
PHOTOS = ([("faceapi", f"{label}.jpg") for label in
           ("neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised")]
          + [("pyfeat", "disgusted.jpg"), ("pyfeat", "surprised.jpg")]
          + [("muxspace", "images", name) for name in
             ("AJ_Cook_0001.jpg", "Al_Gore_0002.jpg", "Abdullah_Nasseef_0001.jpg")])
#: float32 noise between the two (tfjs's CPU kernels and OpenCV's sum in different orders): measured 4.1e-7
#: on the probabilities and 4.3e-6 of 14 on the embeddings; 1e-5 leaves a 20x margin
PROB_TOL = 1e-5
EMBEDDING_TOL = 1e-5        # relative to the largest embedding value


@pytest.fixture(scope="module")
def crops():
    tracker = FaceTracker()
    out = []
    for parts in PHOTOS:
        rgb = read_rgb(shared("faces", "labelled", *parts))
        result = tracker.process_image(rgb)
        assert result.face_found, parts
        out.append(face_crop(rgb, result.landmarks))
    return np.stack(out)


def _run_oracle(crops: np.ndarray, models, tmp) -> dict:
    install = subprocess.run(["bash", str(ORACLE / "install.sh")], capture_output=True, text=True)
    if install.returncode:
        pytest.fail(f"cannot set up the oracle (tests/oracle/install.sh):\n{install.stderr}", pytrace=False)
    crops_path, out_path = tmp / "crops.bin", tmp / "oracle.json"
    crops_path.write_bytes(np.ascontiguousarray(crops, np.uint8).tobytes())
    run = subprocess.run(["node", str(ORACLE / "face_expression.mjs"), str(models), str(crops_path),
                          str(len(crops)), str(out_path)], capture_output=True, text=True, timeout=300)
    if run.returncode:
        pytest.fail(f"the oracle failed:\n{run.stderr}", pytrace=False)
    return json.loads(out_path.read_text())


@pytest.fixture(scope="module")
def results(crops, tmp_path_factory):
    """(ours, oracle): each a dict of probabilities (n, 7) and embeddings (n, 256), float32."""
    manifest, weights = expression_net_paths()
    oracle = _run_oracle(crops, manifest.parent, tmp_path_factory.mktemp("oracle"))
    assert oracle["backend"] == "cpu" and oracle["versions"] == {"faceapi": "1.7.15", "tfjs": "4.22.0"}
    net = ExpressionNet.from_files(manifest, weights)
    embeddings = np.array([net.embedding(c) for c in crops])
    ours = {"embeddings": embeddings, "probabilities": np.array([net.probabilities_from_embedding(e)
                                                                  for e in embeddings])}
    theirs = {"embeddings": np.array([c["embedding"] for c in oracle["crops"]], np.float32),
              "probabilities": np.array([c["probabilities"] for c in oracle["crops"]], np.float32)}
    return ours, theirs


def test_crops_are_real_faces(crops):
    assert crops.shape == (len(PHOTOS), INPUT_SIZE, INPUT_SIZE, 3) and crops.std() > 30


def test_probabilities_match_face_api(results):
    ours, theirs = results
    assert ours["probabilities"].shape == theirs["probabilities"].shape == (len(PHOTOS), 7)
    assert np.abs(ours["probabilities"] - theirs["probabilities"]).max() < PROB_TOL


def test_embeddings_match_face_api(results):
    ours, theirs = results
    assert ours["embeddings"].shape == theirs["embeddings"].shape == (len(PHOTOS), 256)
    scale = np.abs(theirs["embeddings"]).max()
    assert scale > 0.1
    assert np.abs(ours["embeddings"] - theirs["embeddings"]).max() < EMBEDDING_TOL * scale


def test_predicted_expression_agrees(results):
    ours, theirs = results
    assert (ours["probabilities"].argmax(axis=1) == theirs["probabilities"].argmax(axis=1)).all()
    assert len(set(theirs["probabilities"].argmax(axis=1))) >= 3      # the faces are not all read alike
