"""Handle patterns on one avatar, and the shape keys they become (everything after the handles is linear).

``P_k`` is an expression's peak (from its displacement set moved onto the avatar, D -> D') or a
user-detail pattern; its face shape key is ``B @ P_k``, exactly what the per-vertex path would give.
"""

from __future__ import annotations

import numpy as np

from . import EXPRESSIONS
from .crossing import limit_compression, neighbour_pairs
from .displacements import DisplacementSet, to_avatar

KEY_PREFIX = "EA "
DETAIL_KEYS = {"brow_narrow": "EA detail brow narrow", "mouth_open": "EA detail mouth open"}
LIVE_KEY = "EA live"
#: the eyes' channels. "left" is the avatar's own left (+x in the core's frame), as in ARKit's "eyeBlinkLeft".
#: Blink keys live on the face: value 1 closes that eye's lids over the eyeball.
BLINK_KEYS = {"left": "EA blink L", "right": "EA blink R"}
#: Gaze keys live on the eyeball mesh: value 1 turns the eye GAZE_KEY_DEGREES towards the key's direction
#: (left/right as above; up is the face's up). Opposite keys are never both above 0.
GAZE_KEYS = {"left": "EA gaze left", "right": "EA gaze right", "up": "EA gaze up", "down": "EA gaze down"}
GAZE_KEY_DEGREES = 30.0


def expression_key(expression: str) -> str:
    return KEY_PREFIX + expression


def avatar_patterns(library, avatar_handles: np.ndarray) -> dict[str, np.ndarray]:
    """Shape-key name -> handle pattern (100, 3) on the avatar whose handle points are ``avatar_handles``.

    ``library`` is an ``ExpressionLibrary``: each set and the detail patterns are moved onto the
    avatar by the similarity between the neutral they were measured on and the avatar's handles; where the
    avatar's handles sit so close that the motion would drive neighbours through each other, their relative
    motion is shortened (``crossing.limit_compression``; the default avatar's patterns pass unchanged).
    """
    patterns = {}
    for name in EXPRESSIONS:
        if name in library.sets:
            patterns[expression_key(name)] = to_avatar(library.sets[name], avatar_handles).peak
    for name, pattern in library.details.items():
        moved = to_avatar(DisplacementSet(name, library.details_neutral, pattern[None], "detail"), avatar_handles)
        patterns[DETAIL_KEYS[name]] = moved.peak
    pairs = neighbour_pairs(avatar_handles)
    return {key: limit_compression(avatar_handles, pattern, pairs)[0] for key, pattern in patterns.items()}


def shape_key_offsets(basis, patterns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-vertex offsets (n, 3) float32 of each pattern's shape key: ``B @ P_k``."""
    return {name: basis.apply(pattern) for name, pattern in patterns.items()}
