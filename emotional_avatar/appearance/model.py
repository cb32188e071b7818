"""The expression network as the pipeline uses it: landmarks + frame in, the five classes out."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..assets.paths import MODEL_FILES, data_dir, require_file
from ..expression import CLASSES
from .crop import face_crop
from .expression_net import NET_LABELS, ExpressionNet

MANIFEST_FILE = MODEL_FILES["expression_net_manifest"]
WEIGHTS_FILE = MODEL_FILES["expression_net_weights"]

#: how the network's seven labels pool into the five classes: fear shares surprise's raised brows, widened
#: eyes and dropped jaw (AU1+2+5+26), disgust shares anger's lowered brows and raised upper lip (EMFACS)
POOLING = {"neutral": "neutral", "happy": "happy", "sad": "sad", "angry": "angry", "fearful": "surprised",
           "disgusted": "angry", "surprised": "surprised"}
_POOL = np.zeros((len(NET_LABELS), len(CLASSES)))
for _row, _label in enumerate(NET_LABELS):
    _POOL[_row, CLASSES.index(POOLING[_label])] = 1.0


def expression_net_paths(folder: Path | None = None) -> tuple[Path, Path]:
    """(manifest, weights) of the expression network; MissingAssetError naming set-up when absent."""
    models = (folder or data_dir()) / "models"
    return (require_file(models / MANIFEST_FILE, f"model file '{MANIFEST_FILE}'"),
            require_file(models / WEIGHTS_FILE, f"model file '{WEIGHTS_FILE}'"))


@lru_cache(maxsize=2)
def _load(manifest: Path, weights: Path) -> ExpressionNet:
    return ExpressionNet.from_files(manifest, weights)


def load_expression_net(folder: Path | None = None) -> ExpressionNet:
    """The network, read once per process (its weights are immutable and shared)."""
    return _load(*expression_net_paths(folder))


def pool_probabilities(net_probabilities: np.ndarray) -> np.ndarray:
    """The network's (..., 7) probabilities summed into the five ``CLASSES`` (..., 5)."""
    return np.asarray(net_probabilities) @ _POOL


class AppearanceModel:
    """The network applied to a tracked face: ``read(rgb, landmarks)`` crops and runs it once.

    Returns an ``AppearanceReading``: the network's seven probabilities (what the per-user calibration
    learns from, beside the geometry) and their five-class pooling.
    """

    def __init__(self, net: ExpressionNet | None = None):
        self.net = net or load_expression_net()

    def read(self, rgb: np.ndarray, landmarks: np.ndarray) -> "AppearanceReading":
        net_probabilities = self.net(face_crop(rgb, landmarks))
        return AppearanceReading(net_probabilities, pool_probabilities(net_probabilities))


@dataclass(frozen=True, slots=True)
class AppearanceReading:
    """One face's network output: ``net_probabilities`` (7,) in ``NET_LABELS`` order and
    ``probabilities`` (5,) in ``CLASSES`` order."""

    net_probabilities: np.ndarray
    probabilities: np.ndarray


class NetworkClassifier:
    """Person-independent expression classifier: the network's probabilities, pooled into the five classes.

    Needs no neutral frame and no calibration. Chosen over the FACS rules (``PrototypeClassifier``) as the
    default before calibration: on the labelled in-the-wild photos it scores a balanced 0.79 against the
    rules' 0.41, on the crying/laughing video 0.89 against 0.46 (bench/NOTES.md).
    """

    uses_appearance = True
    classes_ = CLASSES

    def predict_proba(self, X: np.ndarray, appearance: np.ndarray | None = None) -> np.ndarray:
        """(n, 5) probabilities from the network's (n, 7) ``appearance``; the geometric ``X`` is not used."""
        if appearance is None:
            raise ValueError("NetworkClassifier needs the expression network's probabilities")
        return pool_probabilities(np.asarray(appearance, dtype=np.float64).reshape(-1, len(NET_LABELS)))
