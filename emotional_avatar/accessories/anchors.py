"""Face handles anchoring named accessories in the contact fit: brows over the brow landmarks, a moustache on the
upper lip.

An anchor pins one coordinate of a part of the accessory (the centroid of some of its vertices) to a landmark,
as a soft row of the contact fit (``contact_fit.fit_on_skin``). Only what skin contact cannot tell is anchored:
where along the face an accessory sits (left-right for brows and beards, the lip line for a moustache); how far
it stands off the skin stays the contact's. MakeHuman's brows sit a brow's height below FaceMesh's brow
contours (3 % of the head's height on the default avatar), so brows are anchored left-right only. A beard is not
anchored: its own shape on the jaw fits it better (bench: 0.16 % mean error without an anchor to the chin, 0.52 % with).
Landmarks: FaceMesh ids -> positions ``(3,)`` in the face's frame (+Y up, +Z forward).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .default.brows import BROW_LOWER, BROW_UPPER

UPPER_LIP = 0
X_AXIS, Y_AXIS = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True)
class Anchor:
    """Pin ``axis · mean(vertices)`` of the placed accessory to ``axis · target``."""

    vertices: np.ndarray      # (k,) int64 accessory vertices whose centroid is anchored
    target: np.ndarray        # (3,)
    axis: np.ndarray          # (3,) unit


def _brow_centre(landmarks: dict, side: str) -> np.ndarray | None:
    ids = BROW_UPPER[side] + BROW_LOWER[side]
    if not all(i in landmarks for i in ids):
        return None
    return np.mean([landmarks[i] for i in ids], axis=0)


def face_anchors(name: str, points: np.ndarray, landmarks: dict) -> list[Anchor]:
    """The anchors of an accessory called ``name`` with vertices ``points (n, 3)`` (as placed), from the face's
    landmarks; [] when the name says nothing or the landmarks are missing."""
    lowered = name.lower()
    P = np.asarray(points, dtype=np.float64)
    if "brow" in lowered:
        right, left = _brow_centre(landmarks, "right"), _brow_centre(landmarks, "left")
        if right is None or left is None:
            return []
        middle = 0.5 * (right[0] + left[0])
        anchors = []
        for centre in (right, left):
            side = np.flatnonzero(np.sign(P[:, 0] - middle) == np.sign(centre[0] - middle))
            if len(side):
                anchors.append(Anchor(side, centre, X_AXIS))
        return anchors
    if ("moustache" in lowered or "mustache" in lowered) and UPPER_LIP in landmarks:
        lip = np.asarray(landmarks[UPPER_LIP], dtype=np.float64)
        bottom = np.flatnonzero(P[:, 1] <= np.quantile(P[:, 1], 0.1))
        return [Anchor(np.arange(len(P)), lip, X_AXIS), Anchor(bottom, lip, Y_AXIS)]
    return []
