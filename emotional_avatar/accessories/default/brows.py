"""Where the default eyebrows go: one centre curve per brow, from FaceMesh brow landmarks or from the eyes.

Brows carry anger, sadness and surprise, so they must sit where a face tracker (and a viewer) looks
for them. Best are landmark positions (the FaceMesh brow contours, e.g. an avatar's handle vertices);
without them the eyes are found in the mesh (the recessed eye sockets) and the brows put above them
by the proportions those landmarks have on the default avatar. Axes: face along +Z, +Y up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ...errors import InvalidInputError
from ...geometry.closest import Surface
from .landmarks import FaceLandmarks

# FaceMesh brow contours, inner end to outer end (subject's right brow first, then left)
BROW_UPPER = {"right": (107, 66, 105, 63, 70), "left": (336, 296, 334, 293, 300)}
BROW_LOWER = {"right": (55, 65, 52, 53, 46), "left": (285, 295, 282, 283, 276)}
BROW_LANDMARKS = tuple(i for contour in (BROW_UPPER, BROW_LOWER) for side in contour.values() for i in side)

# The brow's centre line relative to its eye's centre, in face heights (nose tip to chin): lateral
# offset (+ = away from the nose) and height, inner to outer end. Midpoints of the FaceMesh upper and
# lower contours on the default avatar, whose eyeballs are known.
EYE_TO_BROW = np.array([[-0.236, 0.236], [-0.074, 0.273], [0.098, 0.275], [0.238, 0.244], [0.315, 0.204]])

# Half the brow's thickness along its length (t = 0 inner end, 1 outer end), in face heights:
# a rounded head, the full body, then a taper to a fine tail, as real brows are.
THICKNESS_T = np.array([0.0, 0.025, 0.06, 0.12, 0.3, 0.65, 0.9, 1.0])
THICKNESS = np.array([0.012, 0.030, 0.040, 0.046, 0.046, 0.034, 0.018, 0.006])

# Eye sockets: vertices this far (face heights) behind the front-most skin around them
SOCKET_DEPTH = 0.1


@dataclass(frozen=True)
class BrowGuide:
    """One brow: its centre line ``(k, 3)`` from the inner to the outer end, and which side it is on."""

    centre: np.ndarray
    side: str                  # "right" or "left", the subject's


def half_thickness(t: np.ndarray, face_height: float) -> np.ndarray:
    """Half the brow's thickness at ``t`` in [0, 1] along it (mesh units)."""
    return face_height * np.interp(t, THICKNESS_T, THICKNESS)


def guides_from_landmarks(points: dict) -> list[BrowGuide]:
    """Brows from FaceMesh brow landmark positions ``{landmark id: (3,)}`` (the ids of BROW_LANDMARKS)."""
    missing = [i for i in BROW_LANDMARKS if i not in points]
    if missing:
        raise InvalidInputError(f"brow landmarks {missing} are missing")
    guides = []
    for side in ("right", "left"):
        upper = np.array([points[i] for i in BROW_UPPER[side]], dtype=np.float64)
        lower = np.array([points[i] for i in BROW_LOWER[side]], dtype=np.float64)
        guides.append(BrowGuide(0.5 * (upper + lower), side))
    return guides


def brow_landmarks_from_handles(V: np.ndarray, handle_vertices: np.ndarray) -> dict:
    """The brow landmark positions of a face whose 100 handle vertices (HANDLE_LANDMARKS order) are known."""
    from ...handles.layout import HANDLE_LANDMARKS

    handles = np.asarray(handle_vertices, dtype=np.int64)
    if len(handles) != len(HANDLE_LANDMARKS) or handles.min() < 0 or handles.max() >= len(V):
        raise InvalidInputError("the handle vertices do not fit this mesh")
    where = dict(zip(HANDLE_LANDMARKS.tolist(), handles.tolist()))
    return {i: np.asarray(V[where[i]], dtype=np.float64) for i in BROW_LANDMARKS}


def find_eye_centres(V: np.ndarray, marks: FaceLandmarks) -> np.ndarray:
    """Eye centres ``(2, 3)`` (right, left) of a head mesh: the middle of each recessed eye socket.

    The lids fold into the socket (or the eyeballs sit behind an opening), so the socket is where
    skin lies well behind the front-most skin around it, between the nose tip and the forehead.
    A mesh without such sockets gets the default avatar's proportions (0.5 face heights above the nose
    tip, 0.41 to each side). Within the socket the median is used, robust to stray inner geometry.
    """
    h, nose = marks.face_height, marks.nose_tip
    lateral = V[:, 0] - nose[0]
    window = ((V[:, 1] > nose[1] + 0.1 * h) & (V[:, 1] < nose[1] + 0.9 * h) & (np.abs(lateral) > 0.1 * h)
              & (np.abs(lateral) < 0.7 * h) & (V[:, 2] > nose[2] - 0.8 * h))
    candidates = np.flatnonzero(window)
    front = np.array([V[n, 2].max() for n in cKDTree(V[:, :2]).query_ball_point(V[candidates, :2], 0.06 * h)])
    socket = candidates[front - V[candidates, 2] > SOCKET_DEPTH * h]
    centres = []
    for sign in (-1.0, 1.0):                       # the subject's right is -x
        side = socket[np.sign(lateral[socket]) == sign]
        if len(side) >= 5:
            centres.append(np.median(V[side], axis=0))
        else:
            centres.append(np.array([nose[0] + sign * 0.41 * h, nose[1] + 0.5 * h, nose[2] - 0.4 * h]))
    return np.array(centres)


def guides_from_eyes(eye_centres: np.ndarray, face_height: float) -> list[BrowGuide]:
    """Brows above the eyes ``(2, 3)`` (either order), shaped like the default avatar's (EYE_TO_BROW)."""
    eyes = np.asarray(eye_centres, dtype=np.float64)
    eyes = eyes[np.argsort(eyes[:, 0])]                # the subject's right eye is at -x
    guides = []
    for centre, side, sign in zip(eyes, ("right", "left"), (-1.0, 1.0)):
        points = np.repeat(centre[None], len(EYE_TO_BROW), axis=0)
        points[:, 0] += sign * face_height * EYE_TO_BROW[:, 0]
        points[:, 1] += face_height * EYE_TO_BROW[:, 1]
        guides.append(BrowGuide(points, side))
    return guides


def smooth_curve(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` points along a quadratic fitted to ``points (k, 3)`` by chord length: an even arch, without
    the wiggles of noisy landmarks. Returns ``(n, 3)``."""
    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    u = chord / chord[-1]
    coefficients = [np.polyfit(u, points[:, d], min(2, len(points) - 1)) for d in range(3)]
    t = np.linspace(0.0, 1.0, n)
    return np.stack([np.polyval(c, t) for c in coefficients], axis=1)


def onto_front_skin(surface: Surface, xy: np.ndarray, k: int = 4):
    """The skin points seen from the front at ``xy (m, 2)``: the closest surface points to the front-most
    of the ``k`` front-facing vertices nearest in the front view (never the back of the head or the
    inside of an eye socket)."""
    front = np.flatnonzero(surface.normals[:, 2] > 0.2)
    if len(front) < k:
        raise InvalidInputError("no skin faces the front (does the mesh face +Z with +Y up?)")
    _, near = cKDTree(surface.V[front, :2]).query(xy, k=k)
    z = surface.V[front[near], 2].max(axis=1)
    return surface.closest(np.column_stack([xy, z]))
