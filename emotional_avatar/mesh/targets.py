"""MakeHuman ``.target`` files: sparse per-vertex offsets (``index dx dy dz`` per line)."""

from __future__ import annotations

import gzip
import os

import numpy as np

from ..errors import InvalidInputError


def read_target(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(vertex_indices (k,) int64, offsets (k, 3) float64)``; ``.gz`` files are unpacked."""
    opener = gzip.open if str(path).endswith(".gz") else open
    try:
        with opener(path, "rt", encoding="utf-8") as handle:
            rows = [line.split() for line in handle if line.strip() and not line.startswith("#")]
    except (OSError, EOFError) as exc:
        raise InvalidInputError(f"cannot read target file {path}: {exc}") from None
    try:
        table = np.asarray(rows, dtype=np.float64).reshape(-1, 4)
    except ValueError:
        raise InvalidInputError(f"{path}: expected lines 'index dx dy dz'") from None
    return table[:, 0].astype(np.int64), table[:, 1:]
