"""Opening a closed mouth: cut the lips apart along their line and put a small mouth bag behind the slit.

A scan or a voxel-remeshed head often has its lips joined into one surface (no opening, no mouth bag). The
deformation basis cannot open such a mouth cleanly: an "open mouth" key drags the lower lip away from the
upper one through the skin that joins them, and that skin folds and stretches (on the remeshed test head
36 triangles inverted and an edge stretched 13 times). Here, before the basis is fitted:

1. **Detect** (``is_closed_mouth``): the upper and lower inner-lip handles are joined by a short surface
   path (about their straight distance); on an open mouth the path goes round a corner of the mouth.
2. **The lip line** (``lip_line``): a path of mesh edges from one inner mouth corner (FaceMesh 78) to the
   other (308), kept near the points between the paired upper/lower inner-lip handles, preferring the
   groove where the lips meet (concave vertices cost less), and carried on ``CORNER_EDGES`` edges past
   each corner handle (without them the skin where the lips still meet stretched 4.5 times as the
   remeshed head's mouth opened; with them 2.9).
3. **Split** (``open_closed_mouth``): every vertex inside the line is duplicated; the polygons below the
   line take the copies; the line's ends stay joined. The lip line's edges become two edges, upper and lower.
4. **A mouth bag**: rows of new vertices step into the head from the upper and from the lower edge and
   meet at the back, a lens-shaped pocket as deep as ``BAG_DEPTH`` mouth widths at the middle and none at
   the ends. The mesh stays closed (no new boundary), so an opened mouth shows the bag, not the inside
   of the head's shell. The bag shrinks until none of its edges passes through the skin.
5. **The bag follows its lips** (``MouthCut.followers``): each bag vertex moves as a fixed blend of its
   column's upper and lower edge (``DeformationBasis.fit(followers=...)``). Left to the thin-shell basis,
   the bag lagged behind the lower lip and its first row folded over (26 triangles in "EA detail mouth
   open" on the remeshed head); blended, none folds.

Plain functions over arrays (no Blender). Old vertex indices are kept; the copies and then the bag's
vertices are appended, so the Blender layer can build the same mesh with bmesh and keep every
per-vertex, per-corner and per-polygon attribute.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..deform.regions import shortest_path
from ..errors import AvatarError
from ..geometry.rays import segments_cross
from .polymesh import PolyMesh

#: FaceMesh inner-lip pairs (upper, lower), and the inner corners (subject's right, left)
INNER_PAIRS = ((81, 178), (82, 87), (13, 14), (312, 317), (311, 402))
INNER_CORNERS = (78, 308)
LOWER_LIP = (178, 87, 14, 317, 402, 146, 91, 181, 84, 17, 314, 405, 321, 375)
#: the mouth is closed when a pair's surface path is at most this many times its straight distance
#: (across joined lips ~1; round a corner of an open mouth, 5 and more)
CLOSED_PATH_RATIO = 3.0
#: ... and, on lips that touch at rest, shorter than this fraction of the mouth width
CLOSED_PATH_WIDTH = 0.3
#: an edge's cost is its length times exp(-GROOVE_WEIGHT x concavity): the path follows the lips' groove
GROOVE_WEIGHT = 2.0
#: ... times (1 + (distance from the polyline through the corners and the pairs' middles / this x the mouth
#: width) squared): the line keeps to the lips and does not zigzag
STRAY_WIDTH = 0.06
#: the line goes on this many edges past each inner corner handle (where the lips still meet)
CORNER_EDGES = 2
#: the bag: depth into the head and half height at the middle of the mouth, in mouth widths
BAG_DEPTH = 0.8
BAG_HEIGHT = 0.15
#: rows of new vertices per sheet (upper and lower) between the lip and the bag's back seam
BAG_ROWS = 4
#: the bag's back follows the lip line smoothed by this many averaging passes
SMOOTHING = 20
#: the bag shrinks by these factors until no edge of it passes through the skin
BAG_SCALES = (1.0, 0.75, 0.55, 0.4, 0.3)


@dataclass(frozen=True)
class MouthCut:
    """The mesh with its lips cut and a mouth bag added, and where everything went.

    Old vertices keep their indices; ``mesh.vertices[n_old:]`` are the copies (``lower_copy``) then the bag.
    """

    mesh: PolyMesh                 # the new mesh (old polygons first, in order, then the bag's)
    n_old: int                     # vertices before the cut
    line: np.ndarray               # (m + 2,) the lip line, corner to corner (old indices; the upper edge)
    lower_copy: np.ndarray         # (m,) the copy of each interior line vertex: the lower edge
    lower_polygons: np.ndarray     # old polygons below the line that took the copies
    bag_vertices: np.ndarray       # new vertex indices of the bag (not the copies)
    bag_polygons: np.ndarray       # polygon indices of the bag in ``mesh``
    handles: np.ndarray            # (h,) the handle vertices on the new mesh (lower-lip handles on the copies)
    scale: float                   # the bag's size as a fraction of its full size
    followers: np.ndarray          # (b, 3) each bag vertex, the upper and the lower edge vertex of its column
    follower_weights: np.ndarray   # (b,) how much of the lower edge's motion it takes (the seam 0.5)

    @property
    def added(self) -> int:
        return self.mesh.n_vertices - self.n_old


# -- small mesh helpers -------------------------------------------------------------------------------

def _polygon_edges(mesh: PolyMesh) -> tuple[np.ndarray, np.ndarray]:
    """Directed corner edges (c, 2) of every polygon (vertex, next vertex), and each one's polygon (c,)."""
    poly = np.repeat(np.arange(mesh.n_polygons), mesh.loop_totals)
    corner = np.arange(len(mesh.corner_verts))
    nxt = corner + 1
    last = mesh.loop_starts + mesh.loop_totals - 1
    nxt[last] = mesh.loop_starts
    return np.stack([mesh.corner_verts, mesh.corner_verts[nxt]], axis=1), poly


def _graph(n: int, edges: np.ndarray, weights: np.ndarray) -> sp.csr_matrix:
    g = sp.coo_matrix((np.maximum(weights, 1e-300), (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    return g.maximum(g.T)


def _vertex_normals(V: np.ndarray, T: np.ndarray) -> np.ndarray:
    n = np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]])
    out = np.zeros_like(V)
    for k in range(3):
        np.add.at(out, T[:, k], n)
    return out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-300)


def _concavity(V: np.ndarray, edges: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Per vertex: how far its neighbours' mean lies along its normal, over the mean edge length
    (positive in a groove, negative on a ridge)."""
    n = len(V)
    a, b = np.concatenate([edges[:, 0], edges[:, 1]]), np.concatenate([edges[:, 1], edges[:, 0]])
    count = np.maximum(np.bincount(a, minlength=n), 1)
    mean = np.stack([np.bincount(a, weights=V[b, k], minlength=n) for k in range(3)], axis=1) / count[:, None]
    length = np.bincount(a, weights=np.linalg.norm(V[a] - V[b], axis=1), minlength=n) / count
    return np.einsum("ij,ij->i", mean - V, normals) / np.maximum(length, 1e-300)


def mouth_frame(V: np.ndarray, handle_of: dict[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(right, up, forward, mouth width) of the face from its handle vertices (FaceMesh landmark -> vertex)."""
    p = {k: V[v] for k, v in handle_of.items()}
    right = (p[263] + p[362]) / 2 - (p[33] + p[133]) / 2
    right /= np.linalg.norm(right)
    mouth = np.mean([p[k] for pair in INNER_PAIRS for k in pair], axis=0)
    up = (p[263] + p[362] + p[33] + p[133]) / 4 - mouth
    up -= (up @ right) * right
    up /= np.linalg.norm(up)
    forward = np.cross(right, up)
    if (p[1] - (p[263] + p[33]) / 2) @ forward < 0:          # mirrored data: keep the nose in front
        forward = -forward
    return right, up, forward, float(np.linalg.norm(p[61] - p[291]))


# -- 1. detect ------------------------------------------------------------------------------------------

def lip_paths(mesh: PolyMesh, handle_of: dict[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Per inner-lip pair: the surface path (along mesh edges) from the upper to the lower handle, and
    their straight distance (inf path where the two are not connected)."""
    V = mesh.vertices
    edges, _ = _polygon_edges(mesh)
    graph = _graph(len(V), edges, np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1))
    uppers = [handle_of[u] for u, _ in INNER_PAIRS]
    lowers = [handle_of[lo] for _, lo in INNER_PAIRS]
    dist = dijkstra(graph, directed=False, indices=uppers)
    path = dist[np.arange(len(uppers)), lowers]
    return path, np.linalg.norm(V[uppers] - V[lowers], axis=1)


def is_closed_mouth(mesh: PolyMesh, handle_of: dict[int, int]) -> bool:
    """Whether the lips are one surface: most inner-lip pairs joined by a surface path about as short as
    their distance (``CLOSED_PATH_RATIO``) and short against the mouth's width (``CLOSED_PATH_WIDTH``)."""
    V = mesh.vertices
    width = np.linalg.norm(V[handle_of[61]] - V[handle_of[291]])
    path, straight = lip_paths(mesh, handle_of)
    joined = (path <= CLOSED_PATH_RATIO * straight) & (path < CLOSED_PATH_WIDTH * width)
    return bool(joined.sum() >= 3)


# -- 2. the lip line ------------------------------------------------------------------------------------

def _distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Each point's distance (n,) to the nearest segment of ``polyline`` (k, 3)."""
    best = np.full(len(points), np.inf)
    for a, b in zip(polyline[:-1], polyline[1:]):
        d = b - a
        t = np.clip((points - a) @ d / max(d @ d, 1e-300), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * d), axis=1))
    return best


def lip_line(mesh: PolyMesh, handle_of: dict[int, int]) -> np.ndarray:
    """The lips' line as mesh vertices, from the inner corner 78 to 308: the cheapest path, groove vertices
    cheaper (``GROOVE_WEIGHT``) and the way kept near the polyline through the corners and the middle of
    each inner-lip pair (``STRAY_WIDTH``)."""
    V = mesh.vertices
    edges, _ = _polygon_edges(mesh)
    T = mesh.triangulate()[0]
    right, _, _, _ = mouth_frame(V, handle_of)
    groove = np.clip(_concavity(V, edges, _vertex_normals(V, T)), -1.0, 1.0)
    length = np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1)
    corners = [handle_of[c] for c in INNER_CORNERS]
    if (V[corners[1]] - V[corners[0]]) @ right < 0:
        corners = corners[::-1]
    key = np.sort(edges, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    boundary = np.zeros(len(V), dtype=bool)
    boundary[key[(counts[inverse.ravel()] == 1)].ravel()] = True
    mids = np.array([(V[handle_of[u]] + V[handle_of[lo]]) / 2 for u, lo in INNER_PAIRS])
    guide = np.concatenate([V[corners[:1]], mids[np.argsort(mids @ right)], V[corners[1:]]])
    stray = _distance_to_polyline(V, guide) / (STRAY_WIDTH * np.linalg.norm(V[corners[1]] - V[corners[0]]))
    cost = length * np.exp(-GROOVE_WEIGHT * (groove[edges[:, 0]] + groove[edges[:, 1]]) / 2)
    cost *= 1.0 + ((stray[edges[:, 0]] + stray[edges[:, 1]]) / 2) ** 2
    banned = boundary.copy()
    banned[corners] = False
    line = shortest_path(_graph(len(V), edges, cost), corners[0], corners[1], banned)
    if line is None or len(line) < len(INNER_PAIRS) + 2:
        raise AvatarError("no path along the lips from one corner of the mouth to the other")
    return _extend(line, V, edges, cost, boundary, CORNER_EDGES)


def _extend(line: np.ndarray, V: np.ndarray, edges: np.ndarray, cost: np.ndarray, boundary: np.ndarray,
            steps: int) -> np.ndarray:
    """The line continued ``steps`` edges past each end, each the cheapest edge going on outwards (within
    60 degrees of the last edge's direction): the lips part up to the handles at the corners, and the
    skin beyond them, where they meet, is not torn by the opening."""
    neighbours: dict[int, list[tuple[int, float]]] = {}
    for (a, b), c in zip(edges, cost):
        neighbours.setdefault(int(a), []).append((int(b), float(c)))
        neighbours.setdefault(int(b), []).append((int(a), float(c)))
    line = list(line)
    for _ in range(steps):
        for end in (0, -1):
            tip, before = line[end], line[1] if end == 0 else line[-2]
            ahead = V[tip] - V[before]
            ahead /= max(np.linalg.norm(ahead), 1e-300)
            options = [(c, x) for x, c in neighbours.get(tip, []) if x not in line and not boundary[x]
                       and (V[x] - V[tip]) @ ahead > 0.5 * np.linalg.norm(V[x] - V[tip])]
            if options:
                nxt = min(options)[1]
                line.insert(0, nxt) if end == 0 else line.append(nxt)
    return np.array(line, dtype=np.int64)


# -- 3. the split ---------------------------------------------------------------------------------------

def _sides(mesh: PolyMesh, line: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """For each line edge (line[k], line[k+1]): the polygon on each side, as (upper, lower) arrays, and
    whether the upper polygons wind along the line (line[k] -> line[k+1])."""
    edges, poly = _polygon_edges(mesh)
    lookup = {(int(a), int(b)): int(p) for (a, b), p in zip(edges, poly)}
    along, against = [], []
    for a, b in zip(line[:-1], line[1:]):
        if (int(a), int(b)) not in lookup or (int(b), int(a)) not in lookup:
            raise AvatarError("the lips' line runs along an edge the mesh does not share between two polygons")
        along.append(lookup[int(a), int(b)])
        against.append(lookup[int(b), int(a)])
    along, against = np.array(along), np.array(against)
    V = mesh.vertices
    centre = lambda p: np.array([V[mesh.corner_verts[s:s + t]].mean(axis=0)       # noqa: E731
                                 for s, t in zip(mesh.loop_starts[p], mesh.loop_totals[p])])
    mids = (V[line[:-1]] + V[line[1:]]) / 2
    height = ((centre(along) - mids) @ up - (centre(against) - mids) @ up).mean()
    return (along, against, True) if height > 0 else (against, along, False)


def _lower_fan(mesh: PolyMesh, vertex: int, before: int, after: int, seed: int, stop: int,
               polys_of: dict[int, list[int]]) -> list[int]:
    """The polygons round ``vertex`` on the lower side: from ``seed`` across the edges (vertex, x), x not
    the line's neighbours ``before`` and ``after``; ``stop`` (the lower polygon of the line's previous edge)
    must be reached, and nothing past the line."""
    neighbours = {}
    for p in polys_of[vertex]:
        s, t = mesh.loop_starts[p], mesh.loop_totals[p]
        ring = mesh.corner_verts[s:s + t]
        k = int(np.flatnonzero(ring == vertex)[0])
        neighbours[p] = (int(ring[k - 1]), int(ring[(k + 1) % t]))
    by_edge: dict[int, list[int]] = {}
    for p, pair in neighbours.items():
        for x in pair:
            by_edge.setdefault(x, []).append(p)
    seen, todo = {seed}, [seed]
    while todo:
        p = todo.pop()
        for x in neighbours[p]:
            if x in (before, after):
                continue
            for q in by_edge[x]:
                if q not in seen:
                    seen.add(q)
                    todo.append(q)
    if stop not in seen or any(len(by_edge[x]) != 2 for x in by_edge):
        raise AvatarError("the mesh is not a clean surface at the lips (a vertex there is not manifold)")
    return sorted(seen)


def split_along(mesh: PolyMesh, line: np.ndarray, up: np.ndarray):
    """Duplicate the line's interior vertices; the polygons below it take the copies.

    Returns (vertices, corner_verts, lower polygons, copies, upper-winds-along flag).
    """
    upper, lower, upper_along = _sides(mesh, line, up)
    corner_poly = np.repeat(np.arange(mesh.n_polygons), mesh.loop_totals)
    interior = line[1:-1]
    polys_of: dict[int, list[int]] = {int(v): [] for v in interior}
    at = np.flatnonzero(np.isin(mesh.corner_verts, interior))
    for c in at:
        polys_of[int(mesh.corner_verts[c])].append(int(corner_poly[c]))
    n = mesh.n_vertices
    copies = np.arange(n, n + len(interior))
    corners = mesh.corner_verts.copy()
    below: set[int] = set()
    for k, v in enumerate(interior, start=1):
        fan = _lower_fan(mesh, int(v), int(line[k - 1]), int(line[k + 1]), int(lower[k]), int(lower[k - 1]),
                         polys_of)
        if set(fan) & {int(upper[k]), int(upper[k - 1])}:
            raise AvatarError("the lips' line does not part the surface around it")
        below.update(fan)
        mask = np.isin(corner_poly[at], fan) & (mesh.corner_verts[at] == v)
        corners[at[mask]] = copies[k - 1]
    vertices = np.concatenate([mesh.vertices, mesh.vertices[interior]])
    return vertices, corners, np.array(sorted(below), dtype=np.int64), copies, upper_along


# -- 4. the bag -------------------------------------------------------------------------------------------

def _bag(V_line: np.ndarray, back: np.ndarray, up: np.ndarray, depth: float, height: float,
         rows: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions of the bag's new vertices for the line's interior columns: (upper rows (m, rows, 3),
    lower rows (m, rows, 3), seam (m, 3)); depth and height fall to zero at the corners."""
    seg = np.linalg.norm(np.diff(V_line, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)]) / max(seg.sum(), 1e-300)
    profile = np.sqrt(np.clip(np.sin(np.pi * s[1:-1]), 0.0, 1.0))[:, None]
    t = (np.arange(1, rows + 1) / (rows + 1))[None, :, None]
    # deeper rows follow the line smoothed (a mesh's line zigzags along its edges; a bag column at each
    # zig would make slivers that fold as the lips part)
    smooth = V_line.copy()
    for _ in range(SMOOTHING):
        smooth[1:-1] = 0.5 * smooth[1:-1] + 0.25 * (smooth[:-2] + smooth[2:])
    P = (1 - t) * V_line[1:-1, None, :] + t * smooth[1:-1, None, :]
    into = back * (depth * profile)[:, :, None] * t
    lift = up * (height * profile)[:, :, None] * np.sin(np.pi * t)
    seam = smooth[1:-1] + back * depth * profile
    return P + into + lift, P + into - lift, seam


def _bag_polygons(line: np.ndarray, copies: np.ndarray, first: int, rows: int, upper_along: bool) -> list[list[int]]:
    """The bag's quads (triangles at the corners), wound to continue the lips' surface."""
    m = len(copies)
    per = 2 * rows + 1

    def column(i: int, lower: bool) -> list[int]:
        """Vertices from the lip edge to the seam at column i (0 and m + 1 are the corners)."""
        if i in (0, m + 1):
            return [int(line[i])] * (rows + 2)
        base = first + (i - 1) * per
        edge = int(copies[i - 1]) if lower else int(line[i])
        sheet = [base + rows + r for r in range(rows)] if lower else [base + r for r in range(rows)]
        return [edge, *sheet, base + 2 * rows]

    polygons = []
    for lower in (False, True):
        # the upper lip's polygon winds a -> b along the line when upper_along: its bag continues b -> a
        flip = upper_along != lower
        for i in range(m + 1):
            a, b = column(i, lower), column(i + 1, lower)
            for r in range(rows + 1):
                quad = [a[r], b[r], b[r + 1], a[r + 1]] if not flip else [b[r], a[r], a[r + 1], b[r + 1]]
                unique = list(dict.fromkeys(quad))
                if len(unique) >= 3:
                    polygons.append(unique)
    return polygons


def open_closed_mouth(mesh: PolyMesh, handles: np.ndarray, landmarks: np.ndarray, rows: int = BAG_ROWS,
                      scales=BAG_SCALES) -> MouthCut:
    """Cut a closed mouth's lips apart along their line and add a mouth bag behind the slit.

    ``handles`` (h,) are the handle vertices of FaceMesh ``landmarks`` (h,) (at least the eye corners 33,
    133, 263, 362, the nose tip 1, the mouth corners 61, 291 and the inner lips). Returns the new mesh and
    the maps (``MouthCut``); the handles on the new mesh have each inner-lip pair at one point of the line,
    the upper handle on the upper edge and the lower one on its copy. Raises AvatarError where the mesh
    cannot be cut cleanly (then nothing was changed).
    """
    handles = np.asarray(handles, dtype=np.int64)
    handle_of = dict(zip(np.asarray(landmarks).tolist(), handles.tolist()))
    V = mesh.vertices
    right, up, forward, width = mouth_frame(V, handle_of)
    line = lip_line(mesh, handle_of)
    vertices, corners, below, copies, upper_along = split_along(mesh, line, up)

    # the bag, as large as fits inside the head (no edge of it through the skin near the mouth)
    T = mesh.triangulate()[0]
    near = np.linalg.norm(V[T].mean(axis=1) - V[line].mean(axis=0), axis=1) < 1.5 * width
    near &= ~np.isin(T, line).any(axis=1)
    skin = V[T[near]]
    for scale in scales:
        top, bottom, seam = _bag(V[line], -forward, up, BAG_DEPTH * width * scale, BAG_HEIGHT * width * scale, rows)
        columns = [np.concatenate([V[line[1:-1], None], sheet, seam[:, None]], axis=1) for sheet in (top, bottom)]
        starts = np.concatenate([c[:, :-1].reshape(-1, 3) for c in columns])
        ends = np.concatenate([c[:, 1:].reshape(-1, 3) for c in columns])
        if not segments_cross(starts, ends, skin):
            break
    else:
        raise AvatarError("no room behind the lips for a mouth bag")
    per_column = np.concatenate([top, bottom, seam[:, None]], axis=1).reshape(-1, 3)
    first = len(vertices)
    vertices = np.concatenate([vertices, per_column])
    bag = _bag_polygons(line, copies, first, rows, upper_along)

    totals = np.concatenate([mesh.loop_totals, [len(p) for p in bag]])
    starts = np.concatenate([[0], np.cumsum(totals)[:-1]])
    corner_verts = np.concatenate([corners, np.concatenate(bag)])
    uvs = None
    if mesh.corner_uvs is not None:                  # the bag's corners take the UV of a lip corner nearby
        at = {int(v): mesh.corner_uvs[c] for c, v in enumerate(mesh.corner_verts)}
        column_uv = {int(v): at[int(v)] for v in line}
        for i, v in enumerate(line[1:-1]):
            for w in range(first + i * (2 * rows + 1), first + (i + 1) * (2 * rows + 1)):
                column_uv[w] = at[int(v)]
            column_uv[int(copies[i])] = at[int(v)]
        uvs = np.concatenate([mesh.corner_uvs, np.array([column_uv[int(v)] for p in bag for v in p])])
    new = PolyMesh(vertices, starts, totals, corner_verts, uvs)

    bag_vertices = np.arange(first, len(vertices))
    bag_polygons = np.arange(mesh.n_polygons, new.n_polygons)
    moved = handles_on_cut_mouth(vertices, handles, landmarks, line, copies, bag_vertices)
    # the bag moves as a blend of its column's two lip edges: deeper rows take more of the other lip
    t = np.arange(1, rows + 1) / (rows + 1)
    share = np.concatenate([t / 2, 1 - t / 2, [0.5]])
    columns = np.repeat(np.arange(len(copies)), len(share))
    followers = np.stack([bag_vertices, line[1:-1][columns], copies[columns]], axis=1)
    return MouthCut(new, mesh.n_vertices, line, copies, below, bag_vertices, bag_polygons, moved, float(scale),
                    followers, np.tile(share, len(copies)))


def handles_on_cut_mouth(V: np.ndarray, handles: np.ndarray, landmarks: np.ndarray, line: np.ndarray,
                         lower_edge: np.ndarray, bag: np.ndarray) -> np.ndarray:
    """Handles placed again on a mouth cut before (set-up run again, handles re-snapped), each on its own lip.

    ``line`` and ``lower_edge`` are the cut's (``MouthCut.line``, ``MouthCut.lower_copy``), ``bag`` its
    bag vertices. Each inner-lip pair goes to the line vertex nearest its middle, the upper handle on the
    upper edge and the lower one on its copy; any other handle on the bag goes to the nearest vertex off
    it, and one on the wrong copy of a lip vertex to the right one.
    """
    V = np.asarray(V, dtype=np.float64)
    handles = np.asarray(handles, dtype=np.int64).copy()
    row = {int(lm): k for k, lm in enumerate(np.asarray(landmarks).tolist())}
    interior = np.asarray(line, dtype=np.int64)[1:-1]
    lower_edge = np.asarray(lower_edge, dtype=np.int64)
    copy_of = dict(zip(interior.tolist(), lower_edge.tolist()))
    original_of = {c: o for o, c in copy_of.items()}
    pairs = [k for pair in INNER_PAIRS for k in pair]
    used: set[int] = set()
    for u, lo in INNER_PAIRS:
        middle = (V[handles[row[u]]] + V[handles[row[lo]]]) / 2
        pick = next(int(interior[j]) for j in np.argsort(np.linalg.norm(V[interior] - middle, axis=1))
                    if int(interior[j]) not in used)
        used.add(pick)
        handles[row[u]], handles[row[lo]] = pick, copy_of[pick]
    off_bag = np.setdiff1d(np.arange(len(V)), bag)
    for lm, k in row.items():
        if lm in pairs:
            continue
        v = int(handles[k])
        if lm in LOWER_LIP and v in copy_of:
            handles[k] = copy_of[v]
        elif lm not in LOWER_LIP and v in original_of:
            handles[k] = original_of[v]
        elif np.isin(v, bag):
            taken = set(handles.tolist())
            order = off_bag[np.argsort(np.linalg.norm(V[off_bag] - V[v], axis=1))]
            handles[k] = next(int(w) for w in order if int(w) not in taken)
    if len(np.unique(handles)) != len(handles):
        raise AvatarError("two handles would sit on one vertex of the cut lips (move the handle markers apart)")
    return handles
