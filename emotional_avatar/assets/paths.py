"""Where set-up puts run-time files, and the one clear error when one is missing.

The files live in ``emotional_avatar/data/`` (git-ignored; the built extension carries them).
``EMOTIONAL_AVATAR_DATA`` points elsewhere, for tests and for pipelines with a shared cache.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import MissingAssetError

SETUP_COMMAND = "bash scripts/setup.sh  (or: python -m emotional_avatar setup)"

#: model name -> file name inside ``data_dir()/models``
MODEL_FILES = {
    "face_detector": "face_detection_short_range.tflite",   # BlazeFace short range, 128x128
    "face_landmarks": "face_landmark.tflite",               # FaceMesh v1, 468 points, 192x192
    "iris_landmarks": "iris_landmark.tflite",               # MediaPipe Iris, 71 + 5 points, 64x64 eye crop
    # face-api.js FaceExpressionNet (MIT): TF.js weights manifest + 8-bit quantised weights
    "expression_net_manifest": "face_expression_model-weights_manifest.json",
    "expression_net_weights": "face_expression_model.bin",
}


def data_dir() -> Path:
    """The folder holding fetched run-time files."""
    override = os.environ.get("EMOTIONAL_AVATAR_DATA")
    return Path(override) if override else Path(__file__).resolve().parent.parent / "data"


def require_file(path: Path, what: str) -> Path:
    """Return ``path`` if it is a file, else raise MissingAssetError naming the set-up command."""
    if not path.is_file():
        raise MissingAssetError(f"{what} not found at {path}; run set-up first: {SETUP_COMMAND}")
    return path


def model_path(name: str) -> Path:
    """Path of a model file by its ``MODEL_FILES`` name (e.g. ``face_detector``, ``face_landmarks``)."""
    if name not in MODEL_FILES:
        raise KeyError(f"unknown model {name!r}; known: {sorted(MODEL_FILES)}")
    return require_file(data_dir() / "models" / MODEL_FILES[name], f"model file '{MODEL_FILES[name]}'")


def sample_video(name: str = "sad_to_happy_640x360.mp4") -> Path:
    """A sample face video fetched by set-up (py-feat's test videos, MIT): the main command's default input."""
    return require_file(data_dir() / "samples" / name, f"sample video '{name}'")
