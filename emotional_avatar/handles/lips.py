"""Openings as the mesh draws them: where the lips part (and the eyelids), the two arcs, which skin is which lip.

A camera ray through an inner-lip landmark passes close to where the lips meet, and on a mouth that is
open even slightly it slips through the gap onto the mouth's inside (MakeHuman's mouth bag) or the back
of the head. Pixels cannot tell upper from lower lip there; the mesh can:

- seen from the camera that found the face, the lips' inner edge is where their surface turns away: an
  **occluding contour** (edges between a triangle facing the camera and one facing away), or the mesh's
  boundary where a mouth slit ends it;
- the contour's **corners** are its extremes across the face; they split it into the upper and lower
  **arcs** (two disjoint surface paths from corner to corner);
- the skin facing the camera around it is **labelled** upper or lower lip by which arc is nearer along
  that skin (the lips meet only at the corners, so a path from the lower lip to the upper goes round them).

A closed-mouth mesh (lips joined into one smooth surface) has no such contour: ``find_mouth_opening``
returns None. The eyes are found the same way (``find_opening``): a ray through the lid margin of a head
whose eyeballs are separate objects meets the back of the socket.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra

from ..deform.regions import edge_graph, edge_list_graph, shortest_path

#: the mouth region: the inner-lip points' box grown by this fraction of the face height
BOX_MARGIN = 0.12
#: an inside normal meets the opposite wall within this fraction of the face height
INSIDE_DEPTH = 0.6
#: lips are labelled within this surface distance (fraction of the face height) of the opening
LIP_REACH = 0.35


@dataclass(frozen=True)
class MouthOpening:
    """The loop where the lips part, split at the corners (vertex indices, each arc corner to corner)."""

    upper: np.ndarray          # (a,) the upper lip's inner edge, from the right corner to the left
    lower: np.ndarray          # (b,) the lower lip's inner edge, from the right corner to the left
    corners: np.ndarray        # (2,) right corner, left corner (subject's right: -lateral)
    hidden: np.ndarray         # (n,) bool: vertices of no triangle facing the camera
    lip: np.ndarray            # (n,) int8: +1 upper lip, -1 lower lip, 0 neither (outer skin near the mouth)


def _contour_edges(V, F, front: np.ndarray, in_box: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges (e, 2) in the box between a front- and a back-facing triangle, or on the mesh's boundary,
    and which of them are boundary edges (e,)."""
    edges = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(edges, axis=1)
    unique, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    n_front = np.bincount(inverse, weights=np.tile(front, 3), minlength=len(unique))
    turning = (n_front > 0) & (n_front < counts)
    keep = (turning | (counts == 1)) & in_box[unique].all(axis=1)
    return unique[keep], (counts == 1)[keep]


def _arcs(V, edges: np.ndarray, lateral: np.ndarray, up: np.ndarray):
    """(arc, arc, corners) of one contour component: two disjoint paths between its lateral extremes.

    Where the contour is not a closed loop (a flatter face turns part of a lid towards the camera), its
    vertices are split by the line through the corners instead: above it one arc, below it the other.
    """
    members = np.unique(edges)
    s = V[members] @ lateral
    right, left = int(members[np.argmin(s)]), int(members[np.argmax(s)])
    corners = np.array([right, left])
    graph = edge_list_graph(len(V), edges, V)
    first = shortest_path(graph, right, left)
    if first is None:
        return None
    cut = np.isin(edges, first[1:-1]).any(axis=1)
    second = shortest_path(edge_list_graph(len(V), edges[~cut], V), right, left)
    if second is not None and len(second) >= 3 and len(first) >= 3:
        return first, second, corners
    t = (s - s.min()) / max(np.ptp(s), 1e-12)
    line = (1 - t) * (V[right] @ up) + t * (V[left] @ up)
    height = V[members] @ up - line
    inner = ~np.isin(members, corners)
    sides = [members[inner & (height > 0)], members[inner & (height < 0)]]
    if min(len(side) for side in sides) < 2:
        return None
    arcs = [np.concatenate([[right], side[np.argsort(V[side] @ lateral)], [left]]) for side in sides]
    return arcs[0], arcs[1], corners


def _label_lips(V, F, front, upper, lower, corners, reach, lateral, up) -> np.ndarray:
    """+1 / -1 for skin facing the camera nearer (along that skin) the upper / lower arc, within ``reach``."""
    graph = edge_graph(len(V), F[front], V)
    sources = [np.setdiff1d(arc, corners) for arc in (upper, lower)]
    dist = [dijkstra(graph, directed=False, indices=src, min_only=True, limit=reach) for src in sources]
    label = np.zeros(len(V), dtype=np.int8)
    near = np.minimum(*dist) <= reach
    label[near & (dist[0] < dist[1])] = 1
    label[near & (dist[1] < dist[0])] = -1
    # beyond a corner both arcs are about as near: there the lip is the one above or below the corner
    s, h = V @ lateral, V @ up
    for corner, beyond in ((corners[0], s < s[corners[0]]), (corners[1], s > s[corners[1]])):
        side = near & beyond
        label[side] = np.where(h[side] >= h[corner], 1, -1)
    return label


def find_opening(V: np.ndarray, F: np.ndarray, frame_points: np.ndarray, lateral: np.ndarray, up: np.ndarray,
                 face_height: float, camera: np.ndarray,
                 width: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(upper arc, lower arc, corners, front-facing triangle mask) of the opening framed by ``frame_points``
    (k, 3): the mouth framed by its outer lip line, an eye by its lids. None when the mesh has none there.

    ``lateral`` points to the subject's left, ``up`` to the brows (unit vectors in the mesh's frame);
    ``face_height`` (brows to chin, mesh units) scales every distance, so any unit works; ``camera`` (3,) is
    where the face was seen from; ``width`` the opening's expected width (default: the points' spread).
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    margin = BOX_MARGIN * face_height
    low, high = frame_points.min(axis=0) - margin, frame_points.max(axis=0) + margin
    in_box = np.all((V >= low) & (V <= high), axis=1)
    normals = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    front = np.einsum("ij,ij->i", normals, np.asarray(camera, float) - V[F].mean(axis=1)) > 0
    edges, on_boundary = _contour_edges(V, F, front, in_box)
    if len(edges) == 0:
        return None
    _, labels = connected_components(edge_list_graph(len(V), edges), directed=False)
    centre = frame_points.mean(axis=0)
    width = np.ptp(frame_points @ lateral) if width is None else width
    best = None
    for label in np.unique(labels[edges[:, 0]]):
        part = edges[labels[edges[:, 0]] == label]
        points = V[np.unique(part)]
        if not 0.5 * width < np.ptp(points @ lateral) < 1.3 * width:
            continue              # a nostril's rim or a fold of the chin, not the opening
        distance = np.linalg.norm(points.mean(axis=0) - centre)
        if best is None or distance < best[0]:
            best = (distance, part, on_boundary[labels[edges[:, 0]] == label])
    if best is None:
        return None
    # an opening in the mesh (eye holes, a mouth slit) is its boundary; a lid's fold is a contour too,
    # joined to it at the corners, and the second path between them could run along the fold
    part, boundary = best[1], best[2]
    arcs = _arcs(V, part[boundary], lateral, up) if boundary.sum() >= 6 else None
    arcs = arcs or _arcs(V, part, lateral, up)
    if arcs is None:
        return None
    one, other, corners = arcs
    upper, lower = (one, other) if (V[one] @ up).mean() > (V[other] @ up).mean() else (other, one)
    return upper, lower, corners, front


def find_mouth_opening(V: np.ndarray, F: np.ndarray, lip_points: np.ndarray, lateral: np.ndarray,
                       up: np.ndarray, face_height: float, camera: np.ndarray) -> MouthOpening | None:
    """The opening between the lips framed by ``lip_points`` (k, 3; the outer lip line), with the skin
    around it labelled by lip, or None on a closed mouth (arguments as for ``find_opening``)."""
    found = find_opening(V, F, lip_points, lateral, up, face_height, camera)
    if found is None:
        return None
    upper, lower, corners, front = found
    V, F = np.asarray(V, dtype=np.float64), np.asarray(F, dtype=np.int64)
    label = _label_lips(V, F, front, upper, lower, corners, LIP_REACH * face_height, lateral, up)
    return MouthOpening(upper, lower, corners, ~np.isin(np.arange(len(V)), F[front]), label)
