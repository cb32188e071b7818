"""Neighbouring handles never cross: a handle pattern moved onto another head's layout, made feasible there.

A displacement set is measured on the default avatar's handles and moved onto another head by one similarity
(``displacements.to_avatar``). Where that head's handles sit much closer together than the default's, the same
motion can drive two neighbours through each other. On a 70k-vertex head made from the default one (decimated,
then subdivided: ``bench/setup_speed.py``'s "subdivided"), FaceMesh put the upper and lower edge of each brow
3.1 mm apart against 8.8 mm on the default head; "EA angry" lowers the upper edge 3.5 mm more than the lower
one, so the two crossed and 18 triangles between them folded, at every stiffness of the shell.

There the upper edge ended 0.91 of the pair's length below the lower one.

Only handles of one part are paired, and only in parts that never close on themselves: the brows, the nose,
the cheeks and the face's outline. A blink brings the lids together and pressed lips meet, by design; and
across the lips (the two copies of a lip point where set-up cut a closed mouth open) there is no segment to
keep.

``limit_compression`` leaves every pair alone whose segment keeps at least ``min_ratio`` of its rest length
along itself, and otherwise moves the two displacements towards their mean until it does. On the default
avatar the least a neighbouring segment keeps is 0.39 (anger's bunching brows; happy 0.61, sad 0.63), so
its keys pass unchanged at the bound of 0.2.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..handles.layout import part_of_handle

#: a neighbouring pair may shrink, along its rest direction, to this share of its rest length and no further
MIN_RATIO = 0.2
#: each handle's neighbours: its nearest handles of the same part at rest
NEIGHBOURS = 3
#: the parts whose handles are paired (eyes and lips close by design)
RIGID_PARTS = ("right_brow", "left_brow", "nose", "cheeks", "face_oval")
#: Gauss-Seidel sweeps over the pairs at most (one moved pair can push its neighbour's over the bound)
SWEEPS = 50


def neighbour_pairs(rest_handles: np.ndarray, neighbours: int = NEIGHBOURS, parts=RIGID_PARTS) -> np.ndarray:
    """Pairs ``(p, 2)`` of handle indices (HANDLE_LANDMARKS order), low first: each handle of ``parts`` with its
    ``neighbours`` nearest of the same part at rest."""
    rest_handles = np.asarray(rest_handles, dtype=np.float64)
    part = part_of_handle()
    pairs = set()
    for name in parts:
        members = np.flatnonzero(part == name)
        k = min(neighbours + 1, len(members))
        _, nearest = cKDTree(rest_handles[members]).query(rest_handles[members], k=k)
        for i, row in enumerate(nearest):
            pairs.update((min(members[i], members[j]), max(members[i], members[j])) for j in row[1:])
    return np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)


def limit_compression(rest_handles: np.ndarray, pattern: np.ndarray, pairs: np.ndarray,
                      min_ratio: float = MIN_RATIO, sweeps: int = SWEEPS) -> tuple[np.ndarray, int]:
    """``(pattern (h, 3), pairs moved)``: ``pattern`` with each pair's relative motion shortened where the pair
    would shrink below ``min_ratio`` of its rest length along its rest direction (or pass through each other).

    The pair's mean motion is kept; only their difference is scaled, by the least that meets the bound.
    """
    rest_handles = np.asarray(rest_handles, dtype=np.float64)
    out = np.array(pattern, dtype=np.float64)
    segment = rest_handles[pairs[:, 1]] - rest_handles[pairs[:, 0]]
    length2 = (segment * segment).sum(axis=1)
    moved = 0
    for _ in range(sweeps):
        moved_now = 0
        for (a, b), r, r2 in zip(pairs, segment, length2):
            difference = out[b] - out[a]
            along = difference @ r
            if r2 <= 0 or 1.0 + along / r2 >= min_ratio - 1e-9:
                continue
            scale = (min_ratio - 1.0) * r2 / along            # in (0, 1): the bound met exactly
            mean = (out[a] + out[b]) / 2
            out[a], out[b] = mean - scale * difference / 2, mean + scale * difference / 2
            moved_now += 1
        moved += moved_now
        if not moved_now:
            break
    return out, moved
