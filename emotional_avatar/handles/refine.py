"""Handle hits corrected by what the mesh knows: its mirror symmetry and its lips.

FaceMesh on a render is a few pixels off, differently on each side, and a ray through an inner-lip
landmark can slip between the lips. Left as they were, the default avatar's handles put one lower-lip
point on the mouth bag and the two mouth corners 0.27 and 0.24 units from the middle: "EA happy" became a
lopsided smirk with a dark hole under the lip. Here:

1. **Lips and eyelids.** Where the mesh has a mouth opening (``lips.find_mouth_opening``), the inner-lip handles go to
   its arcs (upper points to the upper arc, lower to the lower, each at the arc vertex nearest its
   landmark's ray; the corners where the arcs come nearest the outer corners); the outer-lip handles stay
   on the outer skin of their own lip. Where an arc is coarse (no vertex within 2% of the face height of a
   ray: a collapse-decimated head's zigzag lip), that handle takes its own lip's skin nearest the ray: two
   rays had chosen one arc vertex, and the middle lower-lip handle went 8 mm to the side. The eyelid
   handles go to the eye opening's arcs the same way.
2. **Symmetry.** On a mirror-symmetric mesh (the plane is fitted to the handle pairs and checked on the
   vertices), each pair's two targets are averaged through the mirror and the pair gets mirrored vertices;
   a midline handle lies on the plane. Where the vertices do not pair up through the plane fitted by
   pairing vertices, it is refined on the surface (``surface_mirror_plane``): a voxel remesh of a
   symmetric head mirrors through a plane that no vertex lies on, and fitted 1.1 degrees off, its handles
   were left unsymmetrised; FaceMesh's error on one side put two right-brow handles 4.1 mm apart against
   7.7 mm on the left, and "EA angry" folded the skin between them. A mesh whose surface is symmetric
   but whose vertices are not gets the averaged targets too, each on its nearest vertex.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..errors import AvatarError
from ..geometry.closest import Surface, vertex_normals
from .layout import HANDLE_LANDMARKS, HANDLE_PARTS
from .lips import MouthOpening, find_mouth_opening, find_opening

#: FaceMesh landmark mirror pairs among the handles (subject's right, left); the rest lie on the midline
MIRROR_PAIRS = (
    *zip(HANDLE_PARTS["right_brow"], HANDLE_PARTS["left_brow"]),
    *zip(HANDLE_PARTS["right_eye"], HANDLE_PARTS["left_eye"]),
    (98, 327), (61, 291), (185, 409), (40, 270), (39, 269), (37, 267), (146, 375), (91, 321), (181, 405),
    (84, 314), (78, 308), (81, 311), (82, 312), (178, 402), (87, 317), (50, 280), (117, 346), (205, 425),
    (67, 297), (54, 284), (162, 389), (234, 454), (132, 361), (172, 397), (150, 379), (176, 400),
)
MIDLINE = (168, 6, 195, 4, 1, 2, 0, 17, 13, 14, 10, 152)
UPPER_INNER, LOWER_INNER, INNER_CORNERS = (82, 81, 13, 311, 312), (178, 87, 14, 317, 402), (78, 308)
OUTER_CORNERS = (61, 291)
UPPER_OUTER = (185, 40, 39, 37, 0, 267, 269, 270, 409)
LOWER_OUTER = (146, 91, 181, 84, 17, 314, 405, 321, 375)
#: a mesh is mirror-symmetric when 95% of its vertices have a mirror image within this fraction of the face
SYMMETRY_TOLERANCE = 0.01
SYMMETRIC_SHARE = 0.95
#: an inner-lip ray passing farther than this share of the face height from every vertex of its arc (a
#: coarse arc) takes its own lip's skin instead (the suite's heads and the default: at most 0.014)
ARC_GAP_SHARE = 0.02

_ROW = {int(landmark): k for k, landmark in enumerate(HANDLE_LANDMARKS)}
assert len(MIRROR_PAIRS) * 2 + len(MIDLINE) == len(HANDLE_LANDMARKS)
assert set(np.ravel(MIRROR_PAIRS)) | set(MIDLINE) == set(_ROW)


def rows(landmarks) -> np.ndarray:
    """Handle rows (HANDLE_LANDMARKS order) of FaceMesh ``landmarks``."""
    return np.array([_ROW[int(lm)] for lm in landmarks], dtype=np.int64)


def face_axes(hits: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(lateral to the subject's left, up, face height) from the handle hits (100, 3)."""
    right, left = rows([p[0] for p in MIRROR_PAIRS]), rows([p[1] for p in MIRROR_PAIRS])
    across = hits[left] - hits[right]
    across = across / np.maximum(np.linalg.norm(across, axis=1, keepdims=True), 1e-12)
    # robust to the pairs where one ray went through an eye or the mouth: the median direction, then the
    # mean of the pairs that agree with it within 15 degrees
    lateral = np.median(across, axis=0)
    lateral /= np.linalg.norm(lateral)
    agree = across @ lateral > np.cos(np.radians(15))
    lateral = across[agree].mean(axis=0) if agree.any() else lateral
    lateral /= np.linalg.norm(lateral)
    up = hits[rows([10])[0]] - hits[rows([152])[0]]
    height = float(np.linalg.norm(up))
    up = up - (up @ lateral) * lateral
    return lateral, up / np.linalg.norm(up), height


def mirror_plane(hits: np.ndarray, lateral: np.ndarray, V: np.ndarray, face_height: float,
                 iterations: int = 8) -> tuple[np.ndarray, float]:
    """The plane ``x . normal = offset`` the face is mirrored in: from the handle pairs, then refined on
    the face's vertices (each reflected point and its nearest vertex are a pair of the mesh's own)."""
    right, left = rows([p[0] for p in MIRROR_PAIRS]), rows([p[1] for p in MIRROR_PAIRS])
    normal = lateral
    offset = float(np.median(((hits[left] + hits[right]) / 2) @ normal))
    face = V[np.linalg.norm(V - hits.mean(axis=0), axis=1) < 0.8 * face_height]
    tree = cKDTree(face)
    for _ in range(iterations):
        partner = face[tree.query(reflect(face, normal, offset))[1]]
        apart = (face - partner) @ normal
        use = np.abs(apart) > 0.05 * face_height
        if use.sum() < 10:
            break
        step = (face[use] - partner[use]) * np.sign(apart[use])[:, None]
        normal = step.sum(axis=0) / np.linalg.norm(step.sum(axis=0))
        offset = float(np.median(((face[use] + partner[use]) / 2) @ normal))
    return normal, offset


def surface_mirror_plane(hits: np.ndarray, V: np.ndarray, F: np.ndarray, normal: np.ndarray, offset: float,
                         face_height: float, iterations: int = 10) -> tuple[np.ndarray, float]:
    """:func:`mirror_plane` refined by point-to-plane ICP: each reflected face vertex against the tangent
    plane of its nearest vertex, so that vertices may slide along the surface. Pairing vertices directly
    let the error slide instead: the remeshed head's plane stayed 1.1 degrees and 1 mm off, though its
    vertices mirror exactly through x = 0."""
    start, offset0 = normal / np.linalg.norm(normal), float(offset)
    near = np.linalg.norm(V - hits.mean(axis=0), axis=1) < 0.8 * face_height
    face, normals = V[near], vertex_normals(V, np.asarray(F).reshape(-1, 3))[near]
    if len(face) < 10:
        return start, offset0
    tree = cKDTree(face)
    e1 = np.cross(start, [0.0, 1.0, 0.0] if abs(start[1]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(start, e1)

    def plane(x):                                   # (tilt along e1, tilt along e2, offset change)
        normal = start + x[0] * e1 + x[1] * e2
        return normal / np.linalg.norm(normal), offset0 + x[2]

    x = np.zeros(3)
    for _ in range(iterations):
        distance, partner = tree.query(reflect(face, *plane(x)))
        use = distance < 0.05 * face_height
        if use.sum() < 10:
            break
        points, target, target_normal = face[use], face[partner[use]], normals[partner[use]]

        def residual(y):
            return ((reflect(points, *plane(y)) - target) * target_normal).sum(axis=1)

        r0 = residual(x)
        jacobian = np.stack([(residual(x + 1e-6 * e) - r0) / 1e-6 for e in np.eye(3)], axis=1)
        step = np.linalg.lstsq(jacobian, -r0, rcond=None)[0]
        x = x + step
        if np.abs(step).max() < 1e-9 * max(face_height, 1e-12):
            break
    return plane(x)


def reflect(points: np.ndarray, lateral: np.ndarray, offset: float) -> np.ndarray:
    return points - 2.0 * ((points @ lateral) - offset)[..., None] * lateral


def is_mirror_symmetric(V: np.ndarray, lateral: np.ndarray, offset: float, face_height: float) -> bool:
    """Whether the mesh's vertices map onto vertices through the plane (to SYMMETRY_TOLERANCE)."""
    distance, _ = cKDTree(V).query(reflect(V, lateral, offset))
    return bool(np.mean(distance < SYMMETRY_TOLERANCE * face_height) >= SYMMETRIC_SHARE)


def is_surface_symmetric(V: np.ndarray, F: np.ndarray, centre: np.ndarray, lateral: np.ndarray, offset: float,
                         face_height: float) -> bool:
    """Whether the face's surface maps onto itself through the plane (its vertices need not): the face's
    vertices (within 0.8 face heights of ``centre``), reflected, lie within SYMMETRY_TOLERANCE of the surface."""
    face = V[np.linalg.norm(V - centre, axis=1) < 0.8 * face_height]
    if len(face) == 0:
        return False
    points = reflect(face, lateral, offset)
    distance = np.linalg.norm(Surface(V, F).closest(points).point - points, axis=1)
    return bool(np.mean(distance < SYMMETRY_TOLERANCE * face_height) >= SYMMETRIC_SHARE)


def _ray_distances(points: np.ndarray, origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
    rel = points - origin
    return np.linalg.norm(rel - (rel @ direction)[:, None] * direction, axis=1)


def _nearest_to_ray(candidates: np.ndarray, V: np.ndarray, origin: np.ndarray, direction: np.ndarray) -> int:
    return int(candidates[np.argmin(_ray_distances(V[candidates], origin, direction))])


def lip_targets(hits, V, origins, directions, opening: MouthOpening,
                max_gap: float = np.inf) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """Hits moved onto their own lip, and the vertices each lip handle may snap to (row -> candidates)."""
    hits = hits.copy()
    allowed: dict[int, np.ndarray] = {}
    upper_skin, lower_skin = np.flatnonzero(opening.lip == 1), np.flatnonzero(opening.lip == -1)
    # (landmarks, where they go, and for the inner lips the lip's skin, taken where the arc is too coarse)
    groups = ((UPPER_INNER, opening.upper[1:-1], upper_skin), (LOWER_INNER, opening.lower[1:-1], lower_skin),
              (UPPER_OUTER, upper_skin, None), (LOWER_OUTER, lower_skin, None),
              (OUTER_CORNERS, np.flatnonzero(opening.lip != 0), None))
    near = cKDTree(V).query(hits)[1]
    for landmarks, candidates, skin in groups:
        if len(candidates) == 0:
            continue
        for row in rows(landmarks):
            if skin is None and np.isin(near[row], candidates):
                allowed[int(row)] = candidates          # an outer ray found its own lip: the hit stands
                continue
            pool = candidates
            vertex = _nearest_to_ray(pool, V, origins[row], directions[row])
            if skin is not None and len(skin) and \
                    _ray_distances(V[[vertex]], origins[row], directions[row])[0] > max_gap:
                pool = skin                             # a coarse arc: its own lip's skin by the ray instead
                vertex = _nearest_to_ray(pool, V, origins[row], directions[row])
            hits[row] = V[vertex]
            allowed[int(row)] = pool
    # the arcs meet deep in the corner of the mouth; the inner corner handle goes where the lips meet at
    # the skin: the contour's point nearest the outer corner's hit (a ray on skin, seldom wrong)
    contour = np.union1d(opening.upper, opening.lower)
    for row, outer in zip(rows(INNER_CORNERS), rows(OUTER_CORNERS)):
        vertex = int(contour[np.argmin(np.linalg.norm(V[contour] - hits[outer], axis=1))])
        hits[row] = V[vertex]
        allowed[int(row)] = np.array([vertex])
    return hits, allowed


#: eye contours (FaceMesh): upper lid, lower lid, corners (outer, inner), per eye
EYES = (((160, 159, 158), (144, 145, 153), (33, 133)), ((387, 386, 385), (373, 374, 380), (263, 362)))


def eye_targets(hits, V, F, origins, directions, lateral, up, height, allowed) -> np.ndarray:
    """Eyelid hits moved onto the eye opening's rim (its arcs), where the eyeballs are not part of the mesh."""
    hits = hits.copy()
    camera = origins.mean(axis=0)
    view = directions.mean(axis=0) / np.linalg.norm(directions.mean(axis=0))
    for upper_lid, lower_lid, corners in EYES:
        # the lids' hits that met skin: no deeper than a corner's (a canthus is skin; a ray that slipped
        # past one goes far deeper)
        points = hits[rows((*upper_lid, *lower_lid, *corners))]
        points = points[points @ view < (hits[rows(corners)] @ view).min() + 0.08 * height]
        width = abs((hits[rows(corners)[0]] - hits[rows(corners)[1]]) @ lateral)    # corners meet skin
        found = find_opening(V, F, points, lateral, up, height, camera, width) if len(points) >= 3 else None
        if found is None:
            continue
        upper, lower, _, _ = found
        for lid, arc in ((upper_lid, upper), (lower_lid, lower)):
            for row in rows(lid):
                vertex = _nearest_to_ray(arc, V, origins[row], directions[row])
                hits[row] = V[vertex]
                allowed[int(row)] = arc
        rim = np.union1d(upper, lower)
        for row in rows(corners):           # a corner's ray meets skin: the rim's point nearest it
            vertex = int(rim[np.argmin(np.linalg.norm(V[rim] - hits[row], axis=1))])
            hits[row] = V[vertex]
            allowed[int(row)] = rim
    return hits


def symmetric_targets(hits: np.ndarray, lateral: np.ndarray, offset: float) -> np.ndarray:
    """Each pair averaged through the mirror plane; midline points put on it."""
    out = hits.copy()
    for right, left in MIRROR_PAIRS:
        r, l = _ROW[right], _ROW[left]
        left_point = (hits[l] + reflect(hits[r], lateral, offset)) / 2
        out[l], out[r] = left_point, reflect(left_point, lateral, offset)
    mid = rows(MIDLINE)
    out[mid] = hits[mid] - ((hits[mid] @ lateral) - offset)[:, None] * lateral
    return out


def choose_vertices(targets: np.ndarray, V: np.ndarray, allowed: dict[int, np.ndarray],
                    mirror_of: np.ndarray | None = None, candidates: int = 32) -> np.ndarray:
    """A distinct vertex per target, nearest first, within ``allowed[row]`` where given.

    With ``mirror_of`` (each vertex's mirror image), the pairs are chosen together: the left handle's
    vertex and its mirror for the right one, so the handles stay symmetric.
    """
    tree = cKDTree(V)
    chosen = np.full(len(targets), -1, dtype=np.int64)
    taken: set[int] = set()
    partner = {}
    if mirror_of is not None:
        partner = {_ROW[l]: _ROW[r] for r, l in MIRROR_PAIRS}
    order = np.argsort(tree.query(targets)[0])
    skipped = set(partner.values())
    for row in order:
        row = int(row)
        if row in skipped:
            continue
        pool = allowed.get(row)
        if pool is not None:
            near = pool[np.argsort(np.linalg.norm(V[pool] - targets[row], axis=1))]
        else:
            near = np.atleast_1d(tree.query(targets[row], k=min(candidates, len(V)))[1])
        pick = next((int(v) for v in near if v not in taken
                     and (row not in partner or int(mirror_of[v]) not in taken and mirror_of[v] != v)), None)
        if pick is None:
            raise AvatarError("the mesh is too coarse around the face for 100 distinct handle vertices")
        chosen[row] = pick
        taken.add(pick)
        if row in partner:
            chosen[partner[row]] = int(mirror_of[pick])
            taken.add(int(mirror_of[pick]))
    return chosen


def _outer_lip_line(hits: np.ndarray, height: float) -> np.ndarray:
    """The outer-lip hits, without those that went through the mouth (far from the others)."""
    points = hits[rows((*UPPER_OUTER, *LOWER_OUTER, 61, 291))]
    keep = np.linalg.norm(points - np.median(points, axis=0), axis=1) < 0.3 * height
    return points[keep]


def refine_handles(hits: np.ndarray, V: np.ndarray, F: np.ndarray, origins: np.ndarray,
                   directions: np.ndarray) -> tuple[np.ndarray, dict]:
    """Handle vertices (100,) from ray hits (100, 3), corrected at the lips and by symmetry, and a report."""
    V = np.asarray(V, dtype=np.float64)
    lateral, up, height = face_axes(hits)
    lateral, offset = mirror_plane(hits, lateral, V, height)
    vertex_symmetric = is_mirror_symmetric(V, lateral, offset, height)
    if not vertex_symmetric:                  # vertices that do not pair up: let them slide on the surface
        lateral, offset = surface_mirror_plane(hits, V, F, lateral, offset, height)
        vertex_symmetric = is_mirror_symmetric(V, lateral, offset, height)
    up = up - (up @ lateral) * lateral
    up /= np.linalg.norm(up)
    opening = find_mouth_opening(V, F, _outer_lip_line(hits, height), lateral, up, height, origins.mean(axis=0))
    allowed: dict[int, np.ndarray] = {}
    if opening is not None:
        hits, allowed = lip_targets(hits, V, origins, directions, opening, ARC_GAP_SHARE * height)
    hits = eye_targets(hits, V, F, origins, directions, lateral, up, height, allowed)
    mirror_of, shape_only = None, False
    if vertex_symmetric:
        hits = symmetric_targets(hits, lateral, offset)
        mirror_of = cKDTree(V).query(reflect(V, lateral, offset))[1]
        on_plane = np.flatnonzero(mirror_of == np.arange(len(V)))
        # a midline handle on a vertex that is its own mirror (a voxel remesh may have none on the plane)
        for row in rows(MIDLINE) if len(on_plane) else ():
            pool = allowed.get(int(row), on_plane)
            pool = np.intersect1d(pool, on_plane) if len(np.intersect1d(pool, on_plane)) else pool
            allowed[int(row)] = pool
    elif is_surface_symmetric(V, F, hits.mean(axis=0), lateral, offset, height):
        hits, shape_only = symmetric_targets(hits, lateral, offset), True
    chosen = choose_vertices(hits, V, allowed, mirror_of)
    report = {"mouth_opening": opening is not None, "mirror_symmetric": mirror_of is not None,
              "surface_symmetric": mirror_of is not None or shape_only,
              "opening_vertices": 0 if opening is None else len(opening.upper) + len(opening.lower) - 2}
    return chosen, report
