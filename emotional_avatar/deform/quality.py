"""Measured deformation checks: is a shape key a face, or a torn, folded or drifting mesh?

Plain functions over arrays (no Blender), for the foreign-head tests and benchmarks:

- ``inverted_triangles``  triangles whose normal flipped against the rest shape, or that collapsed.
- ``edge_stretch``        the worst length ratio of the edges in a region (a tear shows as a large one).
- ``lip_gap`` / ``lips_cross``  the upper inner lip against the lower one at matching x, in the face's frame.
- ``region_motion``       the largest displacement of a set of vertices (the neck cut, the back of the head).
- ``face_frame``, ``boundary_loops``, ``neck_cut``, ``back_of_head``  where those regions are, found on any
  head from its rest shape and its handle landmarks (FaceMesh indices, see ``handles.layout``).

Units are the mesh's own throughout; callers convert (e.g. decimetres x 100 = millimetres).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: a triangle whose area falls under this fraction of its rest area has collapsed (counts as inverted:
#: its normal is then noise, and a shading flip is one small motion away)
COLLAPSE_AREA_RATIO = 1e-2

#: FaceMesh inner-lip landmarks, upper and lower, in matching pairs from the subject's right to left
UPPER_INNER_LIP = (82, 81, 13, 311, 312)
LOWER_INNER_LIP = (87, 178, 14, 402, 317)


def _triangle_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Unnormalised normals (t, 3): twice the area, along the right-hand normal."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return np.cross(b - a, c - a)


def inverted_triangles(rest_V: np.ndarray, deformed_V: np.ndarray, F: np.ndarray,
                       collapse_ratio: float = COLLAPSE_AREA_RATIO) -> np.ndarray:
    """Indices of the triangles that flipped (normal against its rest normal) or collapsed.

    A triangle flips when its deformed normal points away from its rest normal (negative dot), and
    collapses when its area falls below ``collapse_ratio`` of the rest area. Triangles already degenerate
    at rest (zero area) are left out: they have no orientation to lose.
    """
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    n0 = _triangle_normals(np.asarray(rest_V, dtype=np.float64), F)
    n1 = _triangle_normals(np.asarray(deformed_V, dtype=np.float64), F)
    area0 = np.linalg.norm(n0, axis=1)
    area1 = np.linalg.norm(n1, axis=1)
    valid = area0 > 1e-12 * max(area0.max(initial=0.0), 1e-300)
    flipped = (n0 * n1).sum(axis=1) < 0
    collapsed = area1 < collapse_ratio * area0
    return np.flatnonzero(valid & (flipped | collapsed))


def mesh_edges(F: np.ndarray) -> np.ndarray:
    """Unique undirected edges (e, 2) of a triangle list, each as (low index, high index)."""
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def edge_stretch(rest_V: np.ndarray, deformed_V: np.ndarray, edges: np.ndarray,
                 mask: np.ndarray | None = None) -> float:
    """The worst stretch (deformed length / rest length) of the edges with an end in ``mask``.

    ``mask`` is a vertex mask (n,) bool or vertex indices; None takes every edge. Returns 1.0 when no edge
    is selected (nothing stretched). Edges of zero rest length are skipped (their ratio is undefined).
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if mask is not None:
        selected = np.zeros(len(rest_V), dtype=bool)
        selected[np.asarray(mask)] = True
        edges = edges[selected[edges].any(axis=1)]
    l0 = np.linalg.norm(rest_V[edges[:, 0]] - rest_V[edges[:, 1]], axis=1)
    l1 = np.linalg.norm(deformed_V[edges[:, 0]] - deformed_V[edges[:, 1]], axis=1)
    keep = l0 > 0
    return float((l1[keep] / l0[keep]).max(initial=1.0))


def region_motion(rest_V: np.ndarray, deformed_V: np.ndarray, vertices: np.ndarray) -> float:
    """The largest displacement of ``vertices`` (indices or mask) between the two shapes; 0 for none."""
    d = np.asarray(deformed_V, dtype=np.float64)[vertices] - np.asarray(rest_V, dtype=np.float64)[vertices]
    return float(np.linalg.norm(d, axis=1).max(initial=0.0)) if len(d) else 0.0


@dataclass(frozen=True)
class FaceFrame:
    """An orthonormal frame of a face, in mesh coordinates.

    right   : towards the subject's left eye from the right one (the face's +x).
    up      : from the mouth towards the eyes, orthogonal to ``right``.
    forward : out of the face (right x up), so the nose tip is in front of the eyes.
    origin  : the mouth's centre (median of the inner-lip landmarks: one stray handle does not move it).
    """

    origin: np.ndarray
    right: np.ndarray
    up: np.ndarray
    forward: np.ndarray

    def coords(self, points: np.ndarray) -> np.ndarray:
        """Points (n, 3) in this frame: columns (right, up, forward)."""
        rel = np.asarray(points, dtype=np.float64) - self.origin
        return np.stack([rel @ self.right, rel @ self.up, rel @ self.forward], axis=1)


def face_frame(landmark_points: dict[int, np.ndarray]) -> FaceFrame:
    """The face's frame from handle positions, keyed by FaceMesh landmark index.

    Uses the eye corners (33, 133 right eye; 263, 362 left eye), the inner lips and the nose tip (1).
    """
    p = {k: np.asarray(v, dtype=np.float64) for k, v in landmark_points.items()}
    right_eye = (p[33] + p[133]) / 2
    left_eye = (p[263] + p[362]) / 2
    mouth = np.median([p[k] for k in UPPER_INNER_LIP + LOWER_INNER_LIP], axis=0)
    right = left_eye - right_eye
    right /= np.linalg.norm(right)
    up = (left_eye + right_eye) / 2 - mouth
    up -= (up @ right) * right
    up /= np.linalg.norm(up)
    forward = np.cross(right, up)
    if (p[1] - (left_eye + right_eye) / 2) @ forward < 0:     # a mirrored mesh: keep the nose in front
        forward = -forward
    return FaceFrame(mouth, right, up, forward)


def lip_gap(upper: np.ndarray, lower: np.ndarray, frame: FaceFrame, samples: int = 32) -> float:
    """The smallest height of the upper inner lip above the lower one at matching x, in mesh units.

    ``upper`` and ``lower`` are points (k, 3) along each inner lip (any order). Both are taken into the
    face frame, sorted by x, and compared where their x ranges overlap (``samples`` stations, linear
    interpolation between points); negative means the upper lip is below the lower one there.
    """
    u = frame.coords(upper)
    lo = frame.coords(lower)
    u, lo = u[np.argsort(u[:, 0])], lo[np.argsort(lo[:, 0])]
    start, stop = max(u[0, 0], lo[0, 0]), min(u[-1, 0], lo[-1, 0])
    if stop < start:                                  # no common x: compare the middles
        return float(np.median(u[:, 1]) - np.median(lo[:, 1]))
    x = np.linspace(start, stop, samples)
    return float((np.interp(x, u[:, 0], u[:, 1]) - np.interp(x, lo[:, 0], lo[:, 1])).min())


def lip_pairs_on_mouth(upper: np.ndarray, lower: np.ndarray, frame: FaceFrame, radius: float) -> np.ndarray:
    """Mask (k,) of the matching upper/lower lip points that both lie within ``radius`` of the mouth's
    centre: a handle whose ray went through the mouth opening and landed deep inside (on the mouth bag or
    the throat) is not on the lips, and comparing its height would say nothing about them."""
    def near(points):
        return np.linalg.norm(np.asarray(points, dtype=np.float64) - frame.origin, axis=1) < radius

    return near(upper) & near(lower)


def lips_cross(rest_upper: np.ndarray, rest_lower: np.ndarray, upper: np.ndarray, lower: np.ndarray,
               frame: FaceFrame, tolerance: float = 0.0) -> bool:
    """Whether the upper inner lip passes below the lower one anywhere (beyond ``tolerance``).

    Judged against the rest shape: lips that rest apart must not meet through each other; lips that
    rest touching (a closed-mouth mesh, gap ~0) must not invert by more than ``tolerance`` either.
    """
    rest = lip_gap(rest_upper, rest_lower, frame)
    return lip_gap(upper, lower, frame) < min(rest, 0.0) - tolerance


def boundary_loops(F: np.ndarray) -> list[np.ndarray]:
    """The open boundaries of a triangle mesh, one vertex array per connected boundary.

    A boundary edge is used by one triangle only; boundary vertices are grouped by boundary-edge
    connectivity (a pinched vertex joins the loops through it).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    unique, counts = np.unique(e, axis=0, return_counts=True)
    edges = unique[counts == 1]
    if len(edges) == 0:
        return []
    verts, inverse = np.unique(edges, return_inverse=True)
    inverse = inverse.reshape(-1, 2)
    graph = coo_matrix((np.ones(len(edges)), (inverse[:, 0], inverse[:, 1])), shape=(len(verts),) * 2)
    _, labels = connected_components(graph, directed=False)
    return [verts[labels == k] for k in range(labels.max() + 1)]


def neck_cut(V: np.ndarray, F: np.ndarray, frame: FaceFrame) -> np.ndarray:
    """The open boundary lowest on the mesh along the face's up axis: a head's neck cut, or the outer
    edge of a face mask (the loop through its chin). Empty when the mesh has no boundary."""
    loops = boundary_loops(F)
    if not loops:
        return np.zeros(0, dtype=np.int64)
    height = np.asarray(V, dtype=np.float64) @ frame.up
    return loops[int(np.argmin([height[loop].min() for loop in loops]))]


def back_of_head(V: np.ndarray, frame: FaceFrame, ear_points: np.ndarray, eye_points: np.ndarray,
                 vertices: np.ndarray | None = None, margin: float = 0.0) -> np.ndarray:
    """Vertices behind the ears' plane and above the eyes, in the face's frame: the back of the skull.

    The ears' plane is normal to the face's forward axis through the mean of ``ear_points`` (e.g. the
    face-oval landmarks 234 and 454, beside the ears), moved back by ``margin``. Only vertices above the
    mean height of ``eye_points`` count: that leaves out the nape (the neck's, not the face's) and the
    inside of the mouth (deep behind the lips on a face mask, but low). Only the vertices in ``vertices``
    (e.g. the skin's piece) are considered.
    """
    c = frame.coords(V)
    ears = frame.coords(np.atleast_2d(ear_points)).mean(axis=0)
    eyes = frame.coords(np.atleast_2d(eye_points)).mean(axis=0)
    chosen = np.flatnonzero((c[:, 2] < ears[2] - margin) & (c[:, 1] > eyes[1]))
    return chosen if vertices is None else np.intersect1d(chosen, vertices)
