"""The four expressions as ARKit face-unit recipes, after EMFACS prototypes.

Each entry is ``unit -> (peak weight, onset, full)``: the unit ramps (smoothstep) from 0 at time
``onset`` to its peak at time ``full`` of a 0..1 neutral-to-peak sequence, so brows lead and the
mouth follows as in real expressions. Action units in the comments.
"""

from __future__ import annotations

import numpy as np

RECIPES: dict[str, dict[str, tuple[float, float, float]]] = {
    "happy": {                                  # AU6 + AU12 (+ AU25 lips part)
        "mouthSmileLeft": (1.0, 0.0, 0.8), "mouthSmileRight": (1.0, 0.0, 0.8),
        "cheekSquintLeft": (0.7, 0.2, 1.0), "cheekSquintRight": (0.7, 0.2, 1.0),
        "eyeSquintLeft": (0.3, 0.3, 1.0), "eyeSquintRight": (0.3, 0.3, 1.0),
        # the smile lifts the lower lip more than the upper: the jaw and upper lip keep pace, or they cross
        "mouthUpperUpLeft": (0.3, 0.0, 0.8), "mouthUpperUpRight": (0.3, 0.0, 0.8),
        "jawOpen": (0.15, 0.0, 0.8),
    },
    # browDown 1.4 turned the brow's skin 90 degrees on a head of the same shape in centimetres (a fold); at
    # 1.2 it keeps a 66-degree margin. Pressed lips (AU23/24) read neutral to the network: the snarl stays open.
    # The outer brows rise a little so the lowered brows slant into a V, and the lids tighten (AU7): on the dev
    # renders the network's P(angry) went 0.72 -> 0.88, 6/8 -> 7/8 read angry (a narrower, closed snarl: 5/8).
    # The inner brows come down further (browInnerUp run backwards, -0.4: the corrugator's pull, AU4): the V
    # deepens, and on the dev renders P(angry) went 0.88 -> 0.98, 7/8 -> 8/8 (the Cycles render at +8 degrees,
    # read neutral before, 0.35 -> 0.93; a stronger sneer, 1.6, gave 0.94; a wider mouth 0.91).
    # Chosen on yaws -25/-8/+8/+25 (bench/expression_legibility.py --yaws=-25,-8,8,25), not the reported set.
    "angry": {                                  # AU4 + AU7 + AU9/10 + AU20 + AU25: lowered brows, a snarl
        "browDownLeft": (1.2, 0.0, 0.6), "browDownRight": (1.2, 0.0, 0.6), "browInnerUp": (-0.4, 0.0, 0.6),
        "browOuterUpLeft": (0.5, 0.0, 0.6), "browOuterUpRight": (0.5, 0.0, 0.6),
        "eyeSquintLeft": (0.9, 0.1, 0.7), "eyeSquintRight": (0.9, 0.1, 0.7),
        "noseSneerLeft": (1.3, 0.2, 0.9), "noseSneerRight": (1.3, 0.2, 0.9),
        "mouthUpperUpLeft": (1.0, 0.2, 1.0), "mouthUpperUpRight": (1.0, 0.2, 1.0),
        "mouthLowerDownLeft": (0.6, 0.3, 1.0), "mouthLowerDownRight": (0.6, 0.3, 1.0),
        "mouthStretchLeft": (0.7, 0.3, 1.0), "mouthStretchRight": (0.7, 0.3, 1.0),
        "mouthFrownLeft": (0.5, 0.3, 1.0), "mouthFrownRight": (0.5, 0.3, 1.0),
        "jawOpen": (0.1, 0.3, 1.0),
    },
    "surprised": {                              # AU1 + AU2 + AU5 + AU26
        "browInnerUp": (1.0, 0.0, 0.5), "browOuterUpLeft": (1.0, 0.0, 0.5),
        "browOuterUpRight": (1.0, 0.0, 0.5),
        "eyeWideLeft": (1.0, 0.0, 0.5), "eyeWideRight": (1.0, 0.0, 0.5),
        "jawOpen": (0.55, 0.2, 1.0), "mouthFunnel": (0.2, 0.3, 1.0),
    },
    "sad": {                                    # AU1 + AU4 + AU15 + AU17: oblique brows, corners down, chin up
        "browInnerUp": (1.5, 0.0, 0.6), "browDownLeft": (0.4, 0.0, 0.6),
        "browDownRight": (0.4, 0.0, 0.6),
        "mouthFrownLeft": (2.0, 0.2, 0.9), "mouthFrownRight": (2.0, 0.2, 0.9),
        "mouthStretchLeft": (0.3, 0.2, 0.9), "mouthStretchRight": (0.3, 0.2, 0.9),
        "mouthShrugLower": (0.3, 0.3, 1.0), "mouthShrugUpper": (0.7, 0.2, 0.9),   # the chin pushes both lips up
        "eyeBlinkLeft": (0.3, 0.3, 1.0), "eyeBlinkRight": (0.3, 0.3, 1.0),
    },
}

#: the user-detail patterns of Section 5.2, as face units (the per-frame step scales them by how much
#: the user's own brows narrow and mouth opens)
DETAIL_RECIPES: dict[str, dict[str, float]] = {
    "brow_narrow": {"browDownLeft": 1.0, "browDownRight": 1.0},
    "mouth_open": {"jawOpen": 1.0},
}

#: handle parts each detail pattern may move (the rest of the face stays as the expression has it)
DETAIL_PARTS: dict[str, tuple[str, ...]] = {
    "brow_narrow": ("right_brow", "left_brow"),
    "mouth_open": ("outer_lips", "inner_lips", "face_oval"),
}


def smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def unit_weights(recipe: dict[str, tuple[float, float, float]], times: np.ndarray) -> dict[str, np.ndarray]:
    """Weight of each unit at each time of the 0..1 sequence."""
    return {unit: peak * smoothstep((times - onset) / (full - onset))
            for unit, (peak, onset, full) in recipe.items()}
