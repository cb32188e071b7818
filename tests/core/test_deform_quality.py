"""The deformation checks (emotional_avatar.deform.quality) on the default head and its artists' face units.

The default avatar is the MakeHuman base mesh's head (CC0); its 52 ARKit face units were sculpted by
MakeHuman's artists, so they are real deformations with known character: jawOpen opens the mouth wide,
mouthClose (meant to be mixed with jawOpen) pushes the lips through each other when used alone.
"""

import numpy as np
import pytest

from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.deform import quality as q
from emotional_avatar.handles import HANDLE_LANDMARKS
from emotional_avatar.templates.avatar import default_handle_vertices


@pytest.fixture(scope="module")
def head():
    avatar = load_default_avatar()
    V = avatar.head.vertices
    handles = dict(zip(HANDLE_LANDMARKS.tolist(), default_handle_vertices(len(V)).tolist()))
    frame = q.face_frame({k: V[v] for k, v in handles.items()})
    return avatar, V, avatar.head.triangulate()[0], handles, frame


def _shape(avatar, *units):
    return avatar.head.vertices + sum(avatar.face_unit_dense(u) for u in units)


def _lips(points, handles, pairs=slice(None)):
    return (points[[handles[k] for k in q.UPPER_INNER_LIP]][pairs],
            points[[handles[k] for k in q.LOWER_INNER_LIP]][pairs])


def test_the_face_frame_of_the_default_head_is_its_core_frame(head):
    """MakeHuman's frame: +x the subject's left, +y up, +z out of the face; the mouth ~0.87 dm above the pivot.
    The face's own up leans back ~15 degrees from +y (the brow recedes behind the lips)."""
    _, V, _, _, frame = head
    assert frame.right @ [1, 0, 0] > 0.99 and frame.up @ [0, 1, 0] > 0.95 and frame.forward @ [0, 0, 1] > 0.95
    assert frame.up @ [0, 0, 1] < -0.1
    assert 0.7 < frame.origin[1] < 1.0 and frame.origin[2] > 1.1
    assert np.allclose(frame.coords(frame.origin[None])[0], 0)


def test_inverted_triangles_finds_flips_collapses_and_nothing_else(head):
    avatar, V, F, _, _ = head
    assert len(q.inverted_triangles(V, V, F)) == 0
    # mirrored left to right (x -> -x, the winding kept), a normal (nx, ny, nz) becomes (nx, -ny, -nz):
    # the triangles facing the front or back turn over, those facing sideways do not
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    flipped = np.isin(np.arange(len(F)), q.inverted_triangles(V, V * [-1, 1, 1], F))
    assert flipped[np.abs(n[:, 2]) > 0.9].all() and not flipped[np.abs(n[:, 0]) > 0.9].any()
    assert len(q.inverted_triangles(V, 2.0 * V + 1.0, F)) == 0             # scale and move: no flip
    flat = V.copy()
    flat[:, 2] = 0.0                                                        # squashed onto the front plane:
    assert 0 < len(q.inverted_triangles(V, flat, F)) < len(F)              # the back and the sides turn over
    collapsed = V.copy()
    collapsed[F[0]] = V[F[0, 0]]                                            # one triangle to a point
    assert 0 in q.inverted_triangles(V, collapsed, F)
    # the artists' wide-open jaw folds a few triangles at the corners of the mouth bag, none on the face
    folded = q.inverted_triangles(V, _shape(avatar, "jawOpen"), F)
    polygon_of = avatar.head.triangulate()[1]
    assert 1 <= len(folded) <= 12 and np.isin(polygon_of[folded], avatar.mouth_polygons).all()
    assert np.allclose(np.sort(np.abs(V[F[folded]].mean(axis=1)[:, 0])), 0.24, atol=0.02)   # both corners


def test_edge_stretch_is_the_worst_ratio_in_the_region(head):
    avatar, V, F, handles, frame = head
    E = q.mesh_edges(F)
    assert q.edge_stretch(V, V, E) == pytest.approx(1.0)
    assert q.edge_stretch(V, 2.5 * V, E) == pytest.approx(2.5)
    assert q.edge_stretch(V, V, E, np.zeros(len(V), bool)) == 1.0          # nothing selected
    width = np.linalg.norm(V[handles[61]] - V[handles[291]])
    mouth = np.linalg.norm(V - frame.origin, axis=1) < 0.75 * width
    jaw = _shape(avatar, "jawOpen")
    assert 3.0 < q.edge_stretch(V, jaw, E, mouth) < 4.0                    # 3.67: the bound's reference
    top = V[:, 1] > 2.3                                                     # the crown: jawOpen leaves it
    assert q.edge_stretch(V, jaw, E, top) == pytest.approx(1.0)


def test_the_lips_cross_when_mouth_close_is_used_alone(head):
    """mouthClose alone closes the lips through each other; with jawOpen (its intended use) they meet."""
    avatar, V, _, handles, frame = head
    rest = _lips(V, handles)
    width = np.linalg.norm(V[handles[61]] - V[handles[291]])
    on_lips = q.lip_pairs_on_mouth(*rest, frame, 0.6 * width)
    assert on_lips.all()             # every pair on the lips (before issue 14's fix, 178 sat deep in the mouth bag)
    rest = _lips(V, handles, on_lips)
    # the lips meet at rest: the lower lip's edge sits behind the upper's, and the face frame's up axis leans
    # back with the forehead, so the gap reads a fraction of a mm below zero (dm)
    assert abs(q.lip_gap(*rest, frame)) < 0.01
    # (not mouthPucker: it pushes both lips 4.5% forward, which the leaning up axis reads partly as height;
    # nor jawOpen + mouthClose: they bring the lips back to touching, a hair's breadth either side of rest)
    for units, crossed in ((("jawOpen",), False), (("mouthClose",), True)):
        moved = _lips(_shape(avatar, *units), handles, on_lips)
        assert q.lips_cross(*rest, *moved, frame) is crossed, units
    assert q.lip_gap(rest[1], rest[0], frame) < 0                          # upper and lower swapped
    one_side = rest[0].copy()
    one_side[0] -= 0.05 * frame.up                                          # one upper point 5 mm down:
    assert q.lips_cross(*rest, one_side, rest[1], frame)                   # a crossing at one side counts


def test_the_neck_cut_is_the_lowest_boundary_and_the_face_units_leave_it(head):
    avatar, V, F, handles, frame = head
    loops = q.boundary_loops(F)
    assert [len(loop) for loop in loops] == [46]                           # the head's one open edge
    neck = q.neck_cut(V, F, frame)
    assert np.allclose(V[neck, 1], V[:, 1].min())                          # flat, at the bottom
    assert max(q.region_motion(V, _shape(avatar, u), neck) for u in avatar.face_units) <= 0.0011   # <= 0.1 mm
    assert q.region_motion(V, V + [0.0, 0.003, 0.004], neck) == pytest.approx(0.005)
    # a face cut out of the head: the mask's outer edge is its lowest loop
    keep = np.logical_and.reduceat((V[:, 2] > 0.6)[avatar.head.corner_verts], avatar.head.loop_starts)
    mask, old = avatar.head.submesh(keep)
    mask_F = mask.triangulate()[0]
    edge = q.neck_cut(mask.vertices, mask_F, frame)
    loops = q.boundary_loops(mask_F)
    assert len(loops) >= 1 and len(edge) == max(len(loop) for loop in loops)        # the outer edge, all round
    assert np.ptp(mask.vertices[edge, 0]) > 0.9 * np.ptp(mask.vertices[:, 0])


def test_the_back_of_the_head_is_behind_the_ears_and_still(head):
    avatar, V, _, handles, frame = head
    ears = V[[handles[234], handles[454]]]
    eyes = V[[handles[k] for k in (33, 133, 263, 362)]]
    back = q.back_of_head(V, frame, ears, eyes, margin=0.25 * np.linalg.norm(ears[0] - ears[1]))
    assert 50 < len(back) < 400
    assert np.argmin(V[:, 2]) in back and V[back, 2].max() < ears[:, 2].min()
    assert frame.coords(V[back])[:, 1].min() > frame.coords(eyes)[:, 1].mean()       # above the eyes
    assert max(q.region_motion(V, _shape(avatar, u), back) for u in avatar.face_units) == 0.0
    assert len(q.back_of_head(V, frame, ears, eyes, vertices=np.arange(10))) <= 10
