"""Face landmarks found from the mesh geometry alone, for a head that looks along +Z with +Y up.

The MakeHuman base mesh and the default avatar use these axes. The rules read the mid-line
profile (the front-most point at each height near x = nose x): the nose tip is the front-most
vertex, the chin's underside is where the profile falls back towards the neck, and the mouth sits at
a fixed fraction between them (MakeHuman head: nose 6.91, chin 6.15, mouth corners 6.65 dm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InvalidInputError

MOUTH_FRACTION = 0.33      # mouth line: this fraction of the way from the nose tip down to the chin


@dataclass(frozen=True)
class FaceLandmarks:
    """Heights and positions that place the default accessories (mesh units)."""

    nose_tip: np.ndarray     # (3,)
    chin_y: float            # underside of the chin
    mouth_y: float
    top: np.ndarray          # (3,) highest vertex
    centre: np.ndarray       # (3,) centre of the head's bounding box above the chin
    half_width: float        # half the head's width (x) above the chin

    @property
    def face_height(self) -> float:
        """Nose tip to chin: the unit the region rules scale with."""
        return float(self.nose_tip[1] - self.chin_y)


def find_landmarks(V: np.ndarray) -> FaceLandmarks:
    """Landmarks of a head mesh ``V (n, 3)`` facing +Z, +Y up; InvalidInputError if the profile is not a face."""
    V = np.asarray(V, dtype=np.float64)
    nose = V[np.argmax(V[:, 2])]
    top = V[np.argmax(V[:, 1])]
    size = float(top[1] - nose[1])
    if size <= 0:
        raise InvalidInputError("cannot find a face: the front-most point is the highest one (is +Z the front?)")
    band = np.abs(V[:, 0] - nose[0]) < 0.03 * size + 1e-9
    # height bins wider than the mesh's spacing, so that every bin holds front vertices
    step = 0.06 * size
    chin_y = None
    y = nose[1]
    while y > V[:, 1].min():    # walk down the mid-line until the profile falls back to the neck
        sel = band & (V[:, 1] < y) & (V[:, 1] >= y - step)
        if np.any(sel) and V[sel, 2].max() < nose[2] - 0.3 * size:
            chin_y = float(V[band & (V[:, 1] >= y) & (V[:, 2] > nose[2] - 0.3 * size), 1].min())
            break
        y -= step / 3
    if chin_y is None or chin_y >= nose[1]:
        raise InvalidInputError("cannot find the chin on the mesh's mid-line profile")
    mouth_y = nose[1] - MOUTH_FRACTION * (nose[1] - chin_y)
    above = V[V[:, 1] >= chin_y]
    centre = 0.5 * (above.min(axis=0) + above.max(axis=0))
    half_width = 0.5 * float(np.ptp(above[:, 0]))
    return FaceLandmarks(nose, float(chin_y), float(mouth_y), top, centre, half_width)
