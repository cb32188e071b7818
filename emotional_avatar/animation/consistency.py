"""Is a displacement set one face's motion? Checks on the lips, where a misplaced handle shows first.

A handle on the wrong lip or on the mouth's inside moves unlike its neighbours: in a surprise the old
default set dropped two lower inner-lip handles by about 0.2 units while three barely moved, and the lip
tore between them. Three checks, each on the set's peak, in the set's own frame (its neutral):

- **neighbours**: a lip handle moves like the two beside it on its lip contour (its motion minus their
  mean, against the set's largest motion);
- **mirror**: left and right handles mirror each other through the face's middle plane (a recorded face
  is never exactly symmetric: the bound is loose, to catch a broken handle, not a lopsided smile);
- **crossing**: the upper inner lip stays above the lower.
"""

from __future__ import annotations

import numpy as np

from ..handles.refine import MIRROR_PAIRS, face_axes, rows
from .displacements import DisplacementSet

#: lip contours in order round the mouth (FaceMesh landmarks), closed loops
OUTER_LIP_RING = (61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291, 375, 321, 405, 314, 17, 84, 181, 91, 146)
INNER_LIP_RING = (78, 81, 82, 13, 312, 311, 308, 402, 317, 14, 87, 178)
CORNERS = {78: 61, 308: 291}           # inner corner -> outer corner
UPPER_INNER, LOWER_INNER = (81, 82, 13, 312, 311), (178, 87, 14, 317, 402)
#: a handle's motion may differ from its neighbours' mean by this share of the set's largest motion
NEIGHBOUR_BOUND = 0.5
#: a pair's motions may differ through the mirror by this share of the set's largest motion
MIRROR_BOUND = 0.5
#: the upper inner lip may come this close to the lower (share of the face height) before it "crosses"
CROSSING_MARGIN = -0.005


def _scale(frames: np.ndarray) -> float:
    return float(np.linalg.norm(frames, axis=-1).max()) or 1.0


def neighbour_deviation(dset: DisplacementSet) -> dict[int, float]:
    """For each lip handle (FaceMesh landmark), how unlike its two contour neighbours it moves at the peak.

    An inner corner is compared with the outer corner beside it: a corner leads its lip (a smile, a frown),
    so the points next to it on the inner contour move less by nature.
    """
    peak, scale = dset.peak, _scale(dset.frames)
    out = {}
    for ring in (OUTER_LIP_RING, INNER_LIP_RING):
        r = rows(ring)
        mean = (np.roll(peak[r], 1, axis=0) + np.roll(peak[r], -1, axis=0)) / 2
        for landmark, d in zip(ring, np.linalg.norm(peak[r] - mean, axis=1) / scale):
            out[landmark] = float(d)
    for inner, outer in CORNERS.items():
        out[inner] = float(np.linalg.norm(peak[rows([inner])[0]] - peak[rows([outer])[0]]) / scale)
    return out


def mirror_deviation(dset: DisplacementSet) -> dict[tuple[int, int], float]:
    """For each mirrored pair, how far the left motion is from the right one's mirror image, at the peak."""
    lateral, _, _ = face_axes(dset.neutral)          # the mirror plane's normal
    peak, scale = dset.peak, _scale(dset.frames)
    flip = np.eye(3) - 2.0 * np.outer(lateral, lateral)
    return {(r, l): float(np.linalg.norm(peak[rows([l])[0]] - flip @ peak[rows([r])[0]]) / scale)
            for r, l in MIRROR_PAIRS}


def lip_gap(dset: DisplacementSet) -> float:
    """Smallest opening (share of the face height) between the upper and lower inner lip over all frames,
    measured along the face's up axis at the nearest lower point across; below zero, the lips cross."""
    lateral, up, height = face_axes(dset.neutral)
    upper, lower = rows(UPPER_INNER), rows(LOWER_INNER)
    worst = np.inf
    for frame in dset.frames:
        p = dset.neutral + frame
        across = np.abs((p[upper] @ lateral)[:, None] - (p[lower] @ lateral)[None, :]).argmin(axis=1)
        gap = (p[upper] @ up) - (p[lower][across] @ up)
        worst = min(worst, float(gap.min()) / height)
    return worst


def check_set(dset: DisplacementSet) -> list[str]:
    """Problems found in ``dset``, each a sentence naming the handles; empty when it is consistent."""
    problems = []
    bad = {k: v for k, v in neighbour_deviation(dset).items() if v > NEIGHBOUR_BOUND}
    if bad:
        problems.append(f"'{dset.expression}': lip handles {sorted(bad)} move unlike their neighbours "
                        f"(up to {max(bad.values()):.2f} of the largest motion; bound {NEIGHBOUR_BOUND})")
    lopsided = {k: v for k, v in mirror_deviation(dset).items() if v > MIRROR_BOUND}
    if lopsided:
        problems.append(f"'{dset.expression}': handle pairs {sorted(lopsided)} do not mirror each other "
                        f"(up to {max(lopsided.values()):.2f} of the largest motion; bound {MIRROR_BOUND})")
    gap = lip_gap(dset)
    if gap < CROSSING_MARGIN:
        problems.append(f"'{dset.expression}': the upper inner lip goes {-gap:.3f} face heights below the lower")
    return problems
