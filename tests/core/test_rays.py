"""Ray / triangle intersection (geometry.rays): the nearest hit, any hit within depths, segments crossing."""

import numpy as np

from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.geometry.rays import hits_within, nearest_hits, segments_cross

# a unit cube's twelve triangles
CUBE_V = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
CUBE_F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def test_nearest_hit_on_a_cube_from_outside_and_inside():
    origins = np.array([[0.3, 0.4, -2.0], [0.5, 0.5, 0.5], [5.0, 5.0, 5.0]])
    directions = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    tri, depth, bary = nearest_hits(origins, directions, CUBE_V, CUBE_F)
    assert np.allclose(depth[:2], [2.0, 0.5]) and tri[2] == -1 and depth[2] == np.inf
    hit_points = np.einsum("ri,rij->rj", bary[:2], CUBE_V[CUBE_F[tri[:2]]])
    assert np.allclose(hit_points, [[0.3, 0.4, 0.0], [1.0, 0.5, 0.5]])


def test_any_hit_within_depths_sees_the_far_wall_too():
    origin, direction = np.array([[0.5, 0.5, -1.0]]), np.array([[0.0, 0.0, 1.0]])
    corners = CUBE_V[CUBE_F]
    assert hits_within(origin, direction, corners, 0.0, 1.5)[0]             # the near face at 1
    assert not hits_within(origin, direction, corners, 0.0, 0.9)[0]
    assert hits_within(origin, direction, corners, 1.2, 2.5)[0]             # the far face at 2
    assert not hits_within(origin, direction, corners, 2.1, 9.0)[0]


def test_segments_cross_a_wall_but_not_at_their_ends():
    corners = CUBE_V[CUBE_F]
    assert segments_cross([[0.5, 0.5, 0.5]], [[0.5, 0.5, 1.5]], corners)
    assert not segments_cross([[0.5, 0.5, 0.2]], [[0.5, 0.5, 0.8]], corners)
    assert not segments_cross([[0.5, 0.5, 1.0]], [[0.5, 0.5, 1.5]], corners)  # starts on the wall


def test_the_variants_agree_on_the_default_head():
    head = load_default_avatar().head
    V, (F, _) = head.vertices, head.triangulate()
    rng = np.random.default_rng(1)
    weights = rng.dirichlet([1, 1, 1], 400)
    targets = np.einsum("ri,rij->rj", weights, V[F[rng.choice(len(F), 400)]])
    origins = V.mean(0) + [0.0, 0.0, 5.0] + rng.normal(0, 0.5, (400, 3))
    directions = targets - origins
    tri, depth, _ = nearest_hits(origins, directions, V, F)
    assert (tri >= 0).all() and (depth <= 1 + 1e-9).all()                 # nothing beyond the aimed point
    corners = V[F]
    assert hits_within(origins, directions, corners, 1e-9, depth + 1e-6).all()
    assert not hits_within(origins, directions, corners, 1e-9, depth - 1e-6).any()
    ends = origins + directions * (depth + 1e-3)[:, None]
    assert all(segments_cross(o[None], e[None], corners) for o, e in zip(origins[:20], ends[:20]))
