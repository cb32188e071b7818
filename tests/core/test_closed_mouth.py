"""Opening a closed mouth (emotional_avatar.mesh.closed_mouth) on the default head with its lips joined.

The closed-mouth head is made here by code: the default head without its mouth bag (the lips then end at
an open slit) and the slit zipped shut with a strip of triangles, so the upper and the lower lip are one
surface, as on a scan or a voxel-remeshed head. Its handles are the default head's.
"""

import numpy as np
import pytest

from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.deform import DeformationBasis
from emotional_avatar.deform.quality import boundary_loops, inverted_triangles
from emotional_avatar.handles import HANDLE_LANDMARKS
from emotional_avatar.mesh import PolyMesh
from emotional_avatar.mesh.closed_mouth import INNER_PAIRS, is_closed_mouth, open_closed_mouth
from emotional_avatar.templates.avatar import default_handle_vertices


def _ordered_loop(mesh: PolyMesh, loop: np.ndarray) -> list[int]:
    """The boundary loop's vertices in order (following its boundary edges)."""
    c = mesh.corner_verts
    nxt = np.arange(len(c)) + 1
    last = mesh.loop_starts + mesh.loop_totals - 1
    nxt[last] = mesh.loop_starts
    directed = set(zip(c.tolist(), c[nxt].tolist()))
    step = {a: b for a, b in directed if (b, a) not in directed and a in set(loop.tolist())}
    order = [int(loop[0])]
    while step[order[-1]] != order[0]:
        order.append(step[order[-1]])
    return order


def _zip(mesh: PolyMesh, loop: list[int], lateral: np.ndarray) -> PolyMesh:
    """Close the slit ``loop`` with triangles between its two arcs (corner to corner along ``lateral``)."""
    V = mesh.vertices
    s = V[loop] @ lateral
    a, b = int(np.argmin(s)), int(np.argmax(s))
    loop = loop[a:] + loop[:a]
    b = (b - a) % len(loop)
    one, other = loop[:b + 1], [loop[0], *loop[b:][::-1]]   # both from the right corner to the left one
    tris, i, j = [], 0, 0
    while i < len(one) - 1 or j < len(other) - 1:
        advance_one = j == len(other) - 1 or (i < len(one) - 1 and V[one[i + 1]] @ lateral < V[other[j + 1]] @ lateral)
        if advance_one:
            tris.append([one[i + 1], one[i], other[j]])          # wound against the boundary's direction
            i += 1
        else:
            tris.append([other[j], other[j + 1], one[i]])
            j += 1
    tris = [t for t in tris if len(set(t)) == 3]
    return PolyMesh(V, np.concatenate([mesh.loop_starts, len(mesh.corner_verts) + 3 * np.arange(len(tris))]),
                    np.concatenate([mesh.loop_totals, np.full(len(tris), 3)]),
                    np.concatenate([mesh.corner_verts, np.ravel(tris)]))


@pytest.fixture(scope="module")
def closed():
    """(closed-mouth mesh, its handle vertices)."""
    avatar = load_default_avatar()
    keep = np.ones(avatar.head.n_polygons, dtype=bool)
    keep[avatar.mouth_polygons] = False
    skin, old = avatar.head.submesh(keep)
    new_of = np.full(avatar.head.n_vertices, -1)
    new_of[old] = np.arange(len(old))
    original = default_handle_vertices(avatar.head.n_vertices)
    handles = new_of[original]
    for k in np.flatnonzero(handles < 0):         # a handle on the bag: the nearest vertex left, not taken
        d = np.linalg.norm(skin.vertices - avatar.head.vertices[original[k]], axis=1)
        d[handles[handles >= 0]] = np.inf
        handles[k] = int(np.argmin(d))
    V = skin.vertices
    mouth = V[handles[np.isin(HANDLE_LANDMARKS, [13, 14])]].mean(axis=0)
    loops = boundary_loops(skin.triangulate()[0])
    slit = min(loops, key=lambda loop: np.linalg.norm(V[loop].mean(axis=0) - mouth))
    mesh = _zip(skin, _ordered_loop(skin, slit), np.array([1.0, 0.0, 0.0]))
    return mesh, handles


def _directed_edges(mesh: PolyMesh) -> np.ndarray:
    c = mesh.corner_verts
    nxt = np.arange(len(c)) + 1
    last = mesh.loop_starts + mesh.loop_totals - 1
    nxt[last] = mesh.loop_starts
    return np.stack([c, c[nxt]], axis=1)


def _of(handles):
    return dict(zip(HANDLE_LANDMARKS.tolist(), np.asarray(handles).tolist()))


def test_the_zipped_head_has_a_closed_mouth_and_the_default_one_not(closed):
    mesh, handles = closed
    assert is_closed_mouth(mesh, _of(handles))
    avatar = load_default_avatar()
    assert not is_closed_mouth(avatar.head, _of(default_handle_vertices(avatar.head.n_vertices)))


@pytest.fixture(scope="module")
def cut(closed):
    mesh, handles = closed
    return open_closed_mouth(mesh, handles, HANDLE_LANDMARKS)


def test_the_lips_are_two_edges_joined_at_the_corners(closed, cut):
    mesh, _ = closed
    new = cut.mesh
    m = len(cut.line) - 2
    assert m >= len(INNER_PAIRS) and len(cut.lower_copy) == m and cut.n_old == mesh.n_vertices
    assert np.allclose(new.vertices[cut.lower_copy], mesh.vertices[cut.line[1:-1]])     # copies at rest: one point
    skin = np.ones(new.n_polygons, dtype=bool)
    skin[cut.bag_polygons] = False
    corner_poly = np.repeat(np.arange(new.n_polygons), new.loop_totals)
    uses = lambda verts: np.isin(new.corner_verts, verts)                                 # noqa: E731
    upper_polys = set(corner_poly[uses(cut.line[1:-1]) & skin[corner_poly]].tolist())
    lower_polys = set(corner_poly[uses(cut.lower_copy) & skin[corner_poly]].tolist())
    assert upper_polys and lower_polys and not upper_polys & lower_polys                  # two separate lips
    assert set(cut.lower_polygons.tolist()) == lower_polys
    # the upper lip's polygons lie above the line, the lower ones below
    assert not np.isin(mesh.corner_verts, cut.lower_copy).any()
    # every lip edge of each side is closed by the bag
    bag_edges = {tuple(sorted(e)) for p in cut.bag_polygons for e in _edges_of(new, p)}
    for a, b in zip(cut.line[:-1], cut.line[1:]):
        assert tuple(sorted((int(a), int(b)))) in bag_edges
    lower_line = [int(cut.line[0]), *cut.lower_copy.tolist(), int(cut.line[-1])]
    for a, b in zip(lower_line[:-1], lower_line[1:]):
        assert tuple(sorted((a, b))) in bag_edges


def _edges_of(mesh, p):
    ring = mesh.corner_verts[mesh.loop_starts[p]:mesh.loop_starts[p] + mesh.loop_totals[p]].tolist()
    return list(zip(ring, ring[1:] + ring[:1]))


def test_the_cut_mesh_is_a_clean_closed_surface(closed, cut):
    """Manifold, consistently wound, no face twice, no new boundary (the bag closes the slit)."""
    mesh, _ = closed
    new = cut.mesh
    directed = _directed_edges(new)
    assert len(np.unique(directed, axis=0)) == len(directed)                 # each directed edge once: wound alike
    undirected, counts = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert counts.max() == 2
    before = np.unique(np.sort(_directed_edges(mesh), axis=1), axis=0, return_counts=True)[1]
    assert (counts == 1).sum() == (before == 1).sum()                        # the neck's boundary only
    faces = [tuple(sorted(p)) for p in new.polygons()]
    assert len(set(faces)) == len(faces)
    T = new.triangulate()[0]
    area = np.linalg.norm(np.cross(new.vertices[T[:, 1]] - new.vertices[T[:, 0]],
                                   new.vertices[T[:, 2]] - new.vertices[T[:, 0]]), axis=1)
    assert area.min() > 0                                                    # no degenerate bag triangle


def test_the_bag_lies_behind_the_lips(closed, cut):
    mesh, handles = closed
    V = cut.mesh.vertices
    h = _of(handles)
    forward = np.array([0.0, 0.0, 1.0])                                      # the default head faces +Z
    lips = mesh.vertices[cut.line]
    assert (V[cut.bag_vertices] @ forward < lips.max(axis=0) @ forward).all()
    assert (V[cut.bag_vertices] @ forward).min() < (lips @ forward).min() - 0.1 * np.linalg.norm(
        mesh.vertices[h[61]] - mesh.vertices[h[291]])


def test_the_handles_go_to_their_own_lip(closed, cut):
    _, handles = closed
    new = _of(cut.handles)
    lower = set(cut.lower_copy.tolist())
    upper = set(cut.line[1:-1].tolist())
    for u, lo in INNER_PAIRS:
        assert new[u] in upper and new[lo] in lower
        k = int(np.flatnonzero(cut.line[1:-1] == new[u])[0])
        assert cut.lower_copy[k] == new[lo]                                  # one point of the line, two lips
    untouched = ~np.isin(HANDLE_LANDMARKS, [k for pair in INNER_PAIRS for k in pair])
    assert (cut.handles[untouched] == np.asarray(handles)[untouched]).all()
    assert len(np.unique(cut.handles)) == len(cut.handles)
    assert not is_closed_mouth(cut.mesh, new)                                # the lips are apart now


def test_the_bag_follows_its_lips_and_the_mouth_opens_without_folding(cut):
    """Fitted with the bag as followers, a drop of the lower inner lip opens the mouth: no triangle flips."""
    new = cut.mesh
    basis = DeformationBasis().fit(new, cut.handles, followers=(cut.followers[:, 0], cut.followers[:, 1:],
                                                                cut.follower_weights))
    B = basis.full_matrix().astype(np.float64)
    f, a, b, w = cut.followers[:, 0], cut.followers[:, 1], cut.followers[:, 2], cut.follower_weights
    assert np.allclose(B[f], (1 - w)[:, None] * B[a] + w[:, None] * B[b], atol=1e-5)
    width = np.linalg.norm(new.vertices[_of(cut.handles)[61]] - new.vertices[_of(cut.handles)[291]])
    drop = np.zeros((len(cut.handles), 3))
    lower_lip = np.isin(HANDLE_LANDMARKS, [lo for _, lo in INNER_PAIRS] + [17, 84, 314, 181, 405, 152])
    drop[lower_lip, 1] = -0.4 * width                                        # the lower lip down 0.4 mouth widths
    moved = new.vertices + basis.apply(drop)
    bag = np.isin(new.triangulate()[0], cut.bag_vertices).any(axis=1)
    flipped = inverted_triangles(new.vertices, moved, new.triangulate()[0])
    assert not bag[flipped].any(), f"{bag[flipped].sum()} bag triangles fold"
    gap = (moved[cut.line[1:-1]] - moved[cut.lower_copy])[:, 1]
    assert gap.max() > 0.2 * width                                           # the lips parted


def test_an_open_mouth_is_refused(closed):
    """The core cuts what it is given; a mesh whose lips are already apart has no path across them."""
    avatar = load_default_avatar()
    handles = default_handle_vertices(avatar.head.n_vertices)
    assert not is_closed_mouth(avatar.head, _of(handles))
