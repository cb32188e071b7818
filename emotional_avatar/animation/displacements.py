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
from ..files import read_json, write_text
from ..handles.layout import HANDLE_LANDMARKS
from ..geometry.similarity import umeyama
from . import EXPRESSIONS

FORMAT = "emotional_avatar.displacement_sets"
VERSION = 1
N_HANDLES = len(HANDLE_LANDMARKS)
MAX_FRAMES = 10_000        # frames of one set (a 30 fps clip of over five minutes)
MAX_DETAILS = 64
MAX_MAGNITUDE = 1e6        # handle positions and motions, in the face's units
MAX_TEXT = 1_000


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
    doc = read_json(path, "displacement sets")
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise InvalidInputError(f"{path} is not an Emotional Avatar displacement-set file (version {VERSION})")
    if doc.get("handle_landmarks") != HANDLE_LANDMARKS.tolist():
        raise InvalidInputError(f"{path} was made for another handle layout")
    return doc


def load_sets(path: str | Path) -> tuple[dict[str, DisplacementSet], dict[str, np.ndarray]]:
    """Read and validate a file written by ``save_sets``; returns (sets, detail patterns)."""
    doc = read_document(path)
    entries, patterns = doc.get("sets"), doc.get("details", {})
    if not isinstance(entries, dict) or not isinstance(patterns, dict):
        raise InvalidInputError(f"{path}: 'sets' and 'details' must be objects keyed by name")
    unknown = set(entries) - set(EXPRESSIONS)
    if unknown:
        raise InvalidInputError(f"{path}: unknown expressions {sorted(unknown)[:8]} (known: {EXPRESSIONS})")
    if len(patterns) > MAX_DETAILS:
        raise InvalidInputError(f"{path}: {len(patterns)} detail patterns, at most {MAX_DETAILS}")
    sets = {}
    for name, entry in entries.items():
        if not isinstance(entry, dict) or not isinstance(entry.get("source"), str):
            raise InvalidInputError(f"{path}: set '{name}' must give 'neutral', 'frames' and a 'source' text")
        neutral = _numbers(entry.get("neutral"), (N_HANDLES, 3), f"{path}: set '{name}' neutral")
        frames = _numbers(entry.get("frames"), (None, N_HANDLES, 3), f"{path}: set '{name}' frames")
        sets[name] = DisplacementSet(name, neutral, frames, entry["source"][:MAX_TEXT])
    details = {str(name)[:MAX_TEXT]: _numbers(p, (N_HANDLES, 3), f"{path}: detail '{name}'")
               for name, p in patterns.items()}
    return sets, details


def _numbers(value, shape: tuple, what: str) -> np.ndarray:
    """Nested lists of numbers of ``shape`` (``None``: 2..MAX_FRAMES), finite and within MAX_MAGNITUDE."""
    try:
        if not isinstance(value, list):
            raise TypeError(type(value).__name__)
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{what} is malformed: not an array of numbers") from None
    want = tuple(len(a) if s is None else s for s in shape)
    if (a.shape != want or _has_text(value)
            or (shape[0] is None and not 2 <= len(a) <= MAX_FRAMES)):
        layout = "x".join("T" if s is None else str(s) for s in shape)
        raise InvalidInputError(f"{what} is malformed: must be {layout} numbers "
                                f"(T in 2..{MAX_FRAMES}), got shape {a.shape}")
    if not np.isfinite(a).all() or np.abs(a).max(initial=0.0) > MAX_MAGNITUDE:
        raise InvalidInputError(f"{what} holds values that are not finite or beyond +-{MAX_MAGNITUDE:g}")
    return a


def _has_text(value) -> bool:
    """True when nested lists hold anything but numbers (numpy would turn "1.5" or True into numbers)."""
    flat = np.asarray(value, dtype=object).ravel()
    return not all(type(v) in (int, float) for v in flat)
