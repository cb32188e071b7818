"""Handles corrected by the mesh (``handles/refine.py``, ``handles/lips.py``) on the default head.

The rays are those of a frontal camera through noisy landmark positions, as FaceMesh gives them: each side
off by its own few millimetres, and two lower inner-lip rays aimed between the lips, where they slip
through the gap onto the mouth's inside, as the old default handles did.
"""

import numpy as np
import pytest

from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.handles.layout import HANDLE_LANDMARKS
from emotional_avatar.geometry.rays import nearest_hits
from emotional_avatar.handles.refine import (INNER_CORNERS, LOWER_INNER, LOWER_OUTER, MIDLINE, MIRROR_PAIRS,
                                             UPPER_INNER, UPPER_OUTER, refine_handles, rows)
from emotional_avatar.templates.avatar import default_handle_vertices

CAMERA = np.array([0.0, 0.85, 9.0])         # in front of the face (+Z forward, decimetres)


@pytest.fixture(scope="module")
def head():
    avatar = load_default_avatar()
    V, F = avatar.head.vertices, avatar.head.triangulate()[0]
    corner_poly = np.repeat(np.arange(avatar.head.n_polygons), avatar.head.loop_totals)
    in_bag = np.isin(corner_poly, avatar.mouth_polygons)
    bag_only = np.zeros(len(V), bool)
    bag_only[avatar.head.corner_verts[in_bag]] = True
    bag_only[avatar.head.corner_verts[~in_bag]] = False            # the lips' rim is skin too
    return V, F, bag_only


def _deep(V, points):
    """Points inside the mouth: further back than the lips' edge goes (the outer corners' depth, less
    3% of the face height; the lower lip's edge sits 2-5 mm behind the upper's, the mouth bag 9 cm)."""
    handles = V[default_handle_vertices()]
    corners = handles[rows((61, 291)), 2].min()
    return points[:, 2] < corners - 0.03 * np.ptp(handles[:, 1])


def _rays_through(targets):
    directions = targets - CAMERA
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return np.tile(CAMERA, (len(targets), 1)), directions


def _noisy_hits(V, F, seed, through_gap=True):
    """Hits of rays through the shipped handles moved by a few mm, differently on each side."""
    rng = np.random.default_rng(seed)
    targets = V[default_handle_vertices()] + rng.normal(0, 0.02, (100, 3)) * [1, 1, 0]
    if through_gap:          # aimed into the middle of the mouth's slit, the rays pass into the bag
        middle = V[default_handle_vertices()][rows((13, 14))].mean(axis=0)
        for row, side in zip(rows((178, 402)), (-1, 1)):
            targets[row] = middle + [side * 0.03, 0.0, 0.0]
    origins, directions = _rays_through(targets)
    tri, dist, _ = nearest_hits(origins, directions, V, F)
    hits = origins + dist[:, None] * directions
    hits[tri < 0] = targets[tri < 0]
    return hits, origins, directions


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noisy_hits_give_mirrored_handles_on_their_own_lips(head, seed):
    V, F, bag_only = head
    hits, origins, directions = _noisy_hits(V, F, seed)
    assert _deep(V, hits[rows((178, 402))]).any(), "the test's rays no longer slip into the mouth: it tests nothing"

    chosen, report = refine_handles(hits, V, F, origins, directions)
    assert report == {"mouth_opening": True, "mirror_symmetric": True, "surface_symmetric": True,
                      "opening_vertices": report["opening_vertices"]}
    assert len(np.unique(chosen)) == 100
    for right, left in MIRROR_PAIRS:                                  # the mesh's mirror is x = 0
        r, l = rows([right])[0], rows([left])[0]
        assert np.allclose(V[chosen[l]], V[chosen[r]] * [-1, 1, 1], atol=1e-9), (right, left)
    assert np.allclose(V[chosen[rows(MIDLINE)], 0], 0.0, atol=1e-9)
    lips = rows((*UPPER_INNER, *LOWER_INNER, *INNER_CORNERS, *UPPER_OUTER, *LOWER_OUTER))
    assert not _deep(V, V[chosen[lips]]).any(), "a lip handle is inside the mouth"
    upper, lower = V[chosen[rows(UPPER_INNER)]], V[chosen[rows(LOWER_INNER)]]
    assert upper[:, 1].min() > lower[:, 1].max() - 1e-9                # upper inner lip above the lower
    assert V[chosen[rows(UPPER_OUTER)], 1].min() > upper[:, 1].max()
    assert V[chosen[rows(LOWER_OUTER)], 1].max() < V[chosen[rows((61,))[0]], 1] + 1e-9
    face_height = np.ptp(V[default_handle_vertices()][:, 1])
    truth = V[default_handle_vertices()]          # where the noise-free rays land
    error = np.linalg.norm(V[chosen] - truth, axis=1)
    # the sides of the face oval are silhouette points: 2 mm of noise moves their grazing rays by cm
    inner = np.setdiff1d(np.arange(100), rows((234, 454, 162, 389, 132, 361, 172, 397)))
    assert error[lips].max() < 0.05 * face_height and error[inner].max() < 0.1 * face_height


def test_an_asymmetric_head_keeps_its_own_sides_and_still_gets_its_lips_right(head):
    V, F, bag_only = head
    V = V.copy()
    V[V[:, 0] > 0, 2] += 0.08 * V[V[:, 0] > 0, 0]              # the left cheek pushed forward
    hits, origins, directions = _noisy_hits(V, F, 3)
    chosen, report = refine_handles(hits, V, F, origins, directions)
    assert report["mouth_opening"] and not report["mirror_symmetric"] and not report["surface_symmetric"]
    assert not _deep(V, V[chosen[rows((*UPPER_INNER, *LOWER_INNER))]]).any()
    assert V[chosen[rows(UPPER_INNER)], 1].min() > V[chosen[rows(LOWER_INNER)], 1].max() - 1e-9


def test_a_mouth_slit_is_an_opening_too():
    """The mouth bag cut away: the lips end at the mesh's boundary, and the inner handles sit on it."""
    from emotional_avatar.avatar.default import boundary_vertices

    avatar = load_default_avatar()
    keep = np.ones(avatar.head.n_polygons, bool)
    keep[avatar.mouth_polygons] = False
    slit, old_index = avatar.head.submesh(keep)
    V, F = slit.vertices, slit.triangulate()[0]
    # aimed at the shipped handles (off the vertices a little: a ray through a vertex exactly can slip
    # between its triangles); those on the removed lips' inside now look through the slit
    targets = (avatar.head.vertices[default_handle_vertices()]
               + np.random.default_rng(4).normal(0, 0.002, (100, 3)) * [1, 1, 0])
    origins, directions = _rays_through(targets)
    tri, dist, _ = nearest_hits(origins, directions, V, F)
    hits = np.where((tri >= 0)[:, None], origins + dist[:, None] * directions, targets)
    chosen, report = refine_handles(hits, V, F, origins, directions)
    assert report["mouth_opening"]
    rim = set(boundary_vertices(slit).tolist())
    inner = chosen[rows((*UPPER_INNER, *LOWER_INNER, *INNER_CORNERS))]
    assert all(int(v) in rim for v in inner)
    assert V[chosen[rows(UPPER_INNER)], 1].min() > V[chosen[rows(LOWER_INNER)], 1].max() - 1e-9


def test_the_layout_pairs_cover_every_handle_once():
    paired = [lm for pair in MIRROR_PAIRS for lm in pair]
    assert sorted(paired + list(MIDLINE)) == sorted(HANDLE_LANDMARKS.tolist())


def test_a_symmetric_surface_with_unpaired_vertices_gets_mirrored_handles(head):
    """The left half's vertices slid along the surface (1.5 mm): no vertex pairs through the mirror, the
    surface still does. The targets are averaged through it, each on its nearest vertex (left alone, the
    pairs were 3.4% of the face apart in the median, up to 22%)."""
    from emotional_avatar.geometry.closest import Surface

    V, F, _ = head
    rng = np.random.default_rng(5)
    slid = V.copy()
    left = V[:, 0] > 0.01
    slid[left] = Surface(V, F).closest(V[left] + rng.normal(0, 0.015, (left.sum(), 3))).point
    hits, origins, directions = _noisy_hits(slid, F, 0)
    chosen, report = refine_handles(hits, slid, F, origins, directions)
    assert report["mouth_opening"] and not report["mirror_symmetric"] and report["surface_symmetric"]
    height = np.ptp(slid[chosen][:, 1])
    apart = [np.linalg.norm(slid[chosen[rows([r])[0]]] * [-1, 1, 1] - slid[chosen[rows([l])[0]]]) / height
             for r, l in MIRROR_PAIRS]
    assert np.median(apart) < 0.02 and max(apart) < 0.1
