"""The default displacement sets that ship with the extension (``default_expressions.json``).

Authored, not recorded: each expression's ARKit recipe (``recipes.py``) is played on the default
avatar's face units and read at its handle vertices (placed by render-detect-raycast), giving
sequences of 11 frames from neutral to peak in the default avatar's frame. The shared videos
show only happiness and sadness and may not be shipped, so every default is authored the same way.
``scripts/author_default_expressions.py`` regenerates the file; a test checks it is current.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import EXPRESSIONS
from .displacements import DisplacementSet, load_sets
from ..handles.layout import part_of_handle
from .recipes import DETAIL_PARTS, DETAIL_RECIPES, RECIPES, unit_weights

DEFAULT_SETS_PATH = Path(__file__).resolve().parent / "default_expressions.json"
SEQUENCE_FRAMES = 11


def _units_at(avatar, handle_vertices: np.ndarray, weights: dict[str, np.ndarray]) -> np.ndarray:
    """Sum of weighted face units at the handle vertices: (T, 100, 3)."""
    total = None
    for unit, w in weights.items():
        field = avatar.face_unit_dense(unit)[handle_vertices]
        term = np.asarray(w)[..., None, None] * field
        total = term if total is None else total + term
    return total


def author_default_sets(avatar, handle_vertices: np.ndarray) -> tuple[dict[str, DisplacementSet], dict[str, np.ndarray]]:
    """Sets and detail patterns from the default avatar's face units at ``handle_vertices``."""
    handle_vertices = np.asarray(handle_vertices, dtype=np.int64)
    neutral = avatar.head.vertices[handle_vertices]
    times = np.linspace(0.0, 1.0, SEQUENCE_FRAMES)
    sets = {}
    for name in EXPRESSIONS:
        frames = _units_at(avatar, handle_vertices, unit_weights(RECIPES[name], times))
        sets[name] = DisplacementSet(name, neutral, frames,
                                     f"authored: ARKit recipe on the default avatar ({', '.join(RECIPES[name])})")
    parts = part_of_handle()
    details = {}
    for name, recipe in DETAIL_RECIPES.items():
        pattern = _units_at(avatar, handle_vertices, {u: np.float64(w) for u, w in recipe.items()})
        pattern[~np.isin(parts, DETAIL_PARTS[name])] = 0.0      # a detail moves only its own part
        details[name] = pattern
    return sets, details


def load_default_sets() -> tuple[dict[str, DisplacementSet], dict[str, np.ndarray]]:
    """The shipped default sets and detail patterns."""
    return load_sets(DEFAULT_SETS_PATH)


@dataclass(frozen=True)
class ExpressionLibrary:
    """The displacement sets an avatar is set up with, and the user-detail patterns.

    ``details_neutral`` is the neutral the detail patterns were measured on (the default avatar's).
    """

    sets: dict[str, DisplacementSet]
    details: dict[str, np.ndarray]
    details_neutral: np.ndarray
    problems: tuple[str, ...] = ()      # what ``consistency.check_set`` found in the user's recorded sets


def expression_library(custom_path=None) -> ExpressionLibrary:
    """The defaults, with the expressions of ``custom_path`` (recorded by the user) taking their place."""
    from .consistency import check_set

    sets, details = load_default_sets()
    neutral = next(iter(sets.values())).neutral
    problems: list[str] = []
    if custom_path:
        custom, _ = load_sets(custom_path)
        sets = {**sets, **custom}
        problems = [p for s in custom.values() for p in check_set(s)]
    return ExpressionLibrary(sets, details, neutral, tuple(problems))
