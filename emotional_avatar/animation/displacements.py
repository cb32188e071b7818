"""Displacement sets: how the handle points move from neutral to an expression's peak.

``D[t] = M[t] - M[0]`` for the 100 handle points (HANDLE_LANDMARKS order), stored with the neutral
``M[0]`` they were measured on, so that ``to_avatar`` can fit the similarity transform (rotation,
uniform scale) that brings them to another face's size and orientation: ``D' = s R D``.
Stored as JSON (no pickle), validated on load.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..files import write_text
from ..handles.layout import HANDLE_LANDMARKS
from ..geometry.similarity import umeyama
from . import EXPRESSIONS

FORMAT = "emotional_avatar.displacement_sets"
VERSION = 1
N_HANDLES = len(HANDLE_LANDMARKS)


@dataclass(frozen=True)
class DisplacementSet:
    """One expression's handle motion: ``frames (T, 100, 3)`` from neutral (t=0) to peak (t=T-1)."""

    expression: str
    neutral: np.ndarray          # (100, 3) handle positions the motion was measured on
    frames: np.ndarray           # (T, 100, 3) displacements from ``neutral``
    source: str                  # how it was made (for the user and the next engineer)

    def __post_init__(self):
        if self.neutral.shape != (N_HANDLES, 3) or self.frames.ndim != 3 or self.frames.shape[1:] != (N_HANDLES, 3):
            raise InvalidInputError(f"displacement set '{self.expression}': expected neutral (100, 3) and "
                                    f"frames (T, 100, 3), got {self.neutral.shape} and {self.frames.shape}")
        if not (np.isfinite(self.neutral).all() and np.isfinite(self.frames).all()):
            raise InvalidInputError(f"displacement set '{self.expression}' contains NaN or inf")

    @property
    def peak(self) -> np.ndarray:
        return self.frames[-1]

    def at(self, weight: float) -> np.ndarray:
        """Displacement at ``weight`` in [0, 1] along the sequence (linear between stored frames)."""
        position = np.clip(weight, 0.0, 1.0) * (len(self.frames) - 1)
        low = int(np.floor(position))
        high = min(low + 1, len(self.frames) - 1)
        return self.frames[low] + (position - low) * (self.frames[high] - self.frames[low])


def from_landmarks(expression: str, landmarks: np.ndarray, source: str) -> DisplacementSet:
    """A set recorded from aligned landmarks ``(T, 468, 3)``: frame 0 is the neutral, the last the peak.

    Landmarks must already have the head pose removed (aligned to the neutral), as
    ``landmarks.pose.align_to_neutral`` gives them.
    """
    landmarks = np.asarray(landmarks, dtype=np.float64)
    if landmarks.ndim != 3 or landmarks.shape[1:] != (468, 3) or len(landmarks) < 2:
        raise InvalidInputError(f"need at least 2 frames of 468x3 landmarks, got {landmarks.shape}")
    handles = landmarks[:, HANDLE_LANDMARKS]
    return DisplacementSet(expression, handles[0], handles - handles[0], source)


def to_avatar(dset: DisplacementSet, avatar_handles: np.ndarray) -> DisplacementSet:
    """D -> D': the set rotated and scaled onto an avatar whose handle points are ``avatar_handles``."""
    fit = umeyama(dset.neutral, np.asarray(avatar_handles, dtype=np.float64))
    frames = fit.scale * dset.frames @ fit.rotation.T
    return DisplacementSet(dset.expression, np.asarray(avatar_handles, dtype=np.float64), frames,
                           dset.source + " (retargeted)")


def save_sets(path: str | Path, sets: dict[str, DisplacementSet], details: dict[str, np.ndarray] | None = None,
              provenance: dict | None = None, inputs=()) -> None:
    """Write sets (and optional detail patterns, each (100, 3) on the same neutral) as JSON, atomically
    (``files.write_text``; never over one of ``inputs``).

    ``provenance`` (plain JSON values) records how the file was made, e.g. the handle vertices.
    """
    doc = {"provenance": provenance or {}, "format": FORMAT, "version": VERSION, "handle_landmarks": HANDLE_LANDMARKS.tolist(),
           "sets": {name: {"neutral": np.round(s.neutral, 6).tolist(),
                           "frames": np.round(s.frames, 6).tolist(), "source": s.source}
                    for name, s in sets.items()},
           "details": {name: np.round(p, 6).tolist() for name, p in (details or {}).items()}}
    write_text(path, json.dumps(doc, separators=(",", ":")), inputs, "displacement sets")


def read_document(path: str | Path) -> dict:
    """The raw JSON document of a displacement-set file (checked to be one)."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"cannot read displacement sets {path}: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise InvalidInputError(f"{path} is not an Emotional Avatar displacement-set file (version {VERSION})")
    if doc.get("handle_landmarks") != HANDLE_LANDMARKS.tolist():
        raise InvalidInputError(f"{path} was made for another handle layout")
    return doc


def load_sets(path: str | Path) -> tuple[dict[str, DisplacementSet], dict[str, np.ndarray]]:
    """Read and validate a file written by ``save_sets``; returns (sets, detail patterns)."""
    doc = read_document(path)
    try:
        sets = {name: DisplacementSet(name, np.asarray(entry["neutral"], dtype=np.float64),
                                      np.asarray(entry["frames"], dtype=np.float64), str(entry["source"]))
                for name, entry in doc["sets"].items()}
        details = {name: np.asarray(p, dtype=np.float64).reshape(N_HANDLES, 3)
                   for name, p in doc.get("details", {}).items()}
    except (KeyError, TypeError, ValueError) as exc:
        raise InvalidInputError(f"{path}: malformed displacement set ({exc})") from None
    unknown = set(sets) - set(EXPRESSIONS)
    if unknown:
        raise InvalidInputError(f"{path}: unknown expressions {sorted(unknown)} (known: {EXPRESSIONS})")
    return sets, details
