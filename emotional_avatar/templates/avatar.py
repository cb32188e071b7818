"""Handle vertices of the default avatar, as placed when its expressions were authored (no render needed)."""

from __future__ import annotations

import json

import numpy as np

from ..errors import InvalidInputError


def default_handle_vertices(n_vertices: int | None = None) -> np.ndarray:
    """(100,) int64 handle vertices of the default head (from default_expressions.json's provenance)."""
    from ..animation.defaults import DEFAULT_SETS_PATH

    doc = json.loads(DEFAULT_SETS_PATH.read_text())
    handles = np.asarray(doc["provenance"]["handle_vertices"], dtype=np.int64)
    if n_vertices is not None and handles.max() >= n_vertices:
        raise InvalidInputError("the default avatar's handles do not fit this mesh: run Avatar Set-up")
    return handles
