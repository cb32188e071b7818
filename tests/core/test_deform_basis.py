"""DeformationBasis: libigl biharmonic oracle, exact handles, translation, mirror symmetry, robustness."""

import igl
import numpy as np
import pytest
from scipy.spatial import cKDTree

from emotional_avatar.deform import DeformationBasis, mesh_triangles
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import PolyMesh

from makehuman_head import head_cut
from bad_meshes import bad_mesh


@pytest.fixture(scope="module")
def head(makehuman_dir):
    return head_cut(makehuman_dir)[1]


def front_handles(mesh, count=100, seed=0):
    V = mesh.vertices
    front = np.flatnonzero((V[:, 2] > 0.6) & (V[:, 1] > 6.6))
    return np.random.default_rng(seed).choice(front, count, replace=False)


def test_biharmonic_matches_libigl(head):
    V, F = head.vertices, mesh_triangles(head)
    H = front_handles(head)
    u_h = np.random.default_rng(2).normal(scale=0.05, size=(len(H), 3))
    basis = DeformationBasis(ks=0.0, kb=1.0).fit(head, H, fixed_radius=1.0)
    assert 0 < len(basis.fixed_) < len(V) // 2
    u = basis.apply(u_h)
    assert u.dtype == np.float32 and u.shape == V.shape
    b = np.concatenate([H, basis.fixed_])
    reference = igl.harmonic(V, F, b, np.concatenate([u_h, np.zeros((len(basis.fixed_), 3))]), 2)
    assert np.abs(u - reference).max() < 1e-5 * np.abs(u_h).max()
    # ks > 0 adds membrane stiffness: a different, still exact-at-handles answer
    stiff = DeformationBasis(ks=10.0, kb=1.0).fit(head, H, fixed_radius=1.0).apply(u_h)
    assert np.abs(stiff - reference).max() > 1e-3 * np.abs(u_h).max()


def test_handles_exact_and_fixed_still(head):
    H = front_handles(head)
    fixed = np.flatnonzero(head.vertices[:, 1] < 6.0)
    u_h = np.random.default_rng(3).normal(size=(len(H), 3)).astype(np.float32)
    basis = DeformationBasis().fit(head, H, fixed=fixed)
    u = basis.apply(u_h)
    assert np.array_equal(u[H], u_h)
    assert np.all(u[fixed] == 0)
    assert np.all(np.isfinite(u)) and np.abs(u).max() < 10 * np.abs(u_h).max()
    # out= path gives the same answer
    out = np.zeros_like(u)
    assert np.array_equal(basis.apply(u_h, out=out), u)


def test_common_translation_moves_everything(head):
    H = front_handles(head)
    t = np.array([0.3, -0.2, 0.1])
    u = DeformationBasis().fit(head, H).apply(np.tile(t, (len(H), 1)))
    np.testing.assert_allclose(u, np.tile(t, (head.n_vertices, 1)), atol=2e-5)


def test_mirrored_mesh_gives_mirrored_result(head):
    V = head.vertices
    mirror = np.array([-1.0, 1.0, 1.0])
    # the MakeHuman head is left-right symmetric: pair every vertex with its mirror image
    dist, partner = cKDTree(V).query(V * mirror)
    assert dist.max() < 1e-3
    H = front_handles(head, 60, seed=4)
    u_h = np.random.default_rng(5).normal(scale=0.05, size=(len(H), 3))
    u = DeformationBasis().fit(head, H, fixed_radius=1.0).apply(u_h)
    # mirrored mesh (reflected copy, reversed winding), mirrored handles -> mirrored result
    flipped = PolyMesh.from_triangles(V * mirror, mesh_triangles(head)[:, ::-1])
    u_flip = DeformationBasis().fit(flipped, H, fixed_radius=1.0).apply(u_h * mirror)
    np.testing.assert_allclose(u_flip, u * mirror, atol=1e-5)
    # and through the symmetry pairing, on the original mesh: handles at the partner vertices
    u_pair = DeformationBasis().fit(head, partner[H], fixed_radius=1.0).apply(u_h * mirror)
    scale = np.abs(u_h).max()
    assert np.abs(u_pair[partner] - u * mirror).max() < 0.05 * scale     # mesh symmetric to 1e-3 only


def test_bad_mesh_finite_and_unconstrained_parts_still():
    mesh = bad_mesh()
    basis = DeformationBasis().fit(mesh, [0, 6])
    u = basis.apply(np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]))
    assert np.all(np.isfinite(u))
    np.testing.assert_array_equal(basis.unconstrained_, [9, 10, 11, 12])
    assert np.all(u[[9, 10, 11, 12]] == 0)
    assert np.array_equal(u[[0, 6]], [[0, 0, 1], [0, 1, 0]])
    # the duplicate of a vertex moves like the vertex it copies is connected to (finite, bounded)
    assert np.abs(u).max() < 10


def test_loose_vertex_as_handle_moves_alone():
    mesh = bad_mesh()
    basis = DeformationBasis().fit(mesh, [0, 12])
    u = basis.apply(np.array([[0, 0, 1.0], [5.0, 0, 0]]))
    assert np.array_equal(u[12], [5, 0, 0]) and np.all(np.isfinite(u))
    # the zero-area triangle (1, 5, 8) joins 5..8 to the quad by edges but by no stiffness:
    # without a handle of their own they are held still rather than solved singularly
    np.testing.assert_array_equal(basis.unconstrained_, [5, 6, 7, 8, 9, 10, 11])


@pytest.mark.parametrize("handles", [[], [0, 0], [99], [0.5]])
def test_bad_handles_raise(handles):
    with pytest.raises(InvalidInputError):
        DeformationBasis().fit(bad_mesh(), np.array(handles))


def test_wrong_handle_shape_raises(head):
    basis = DeformationBasis().fit(head, front_handles(head, 10))
    with pytest.raises(InvalidInputError):
        basis.apply(np.zeros((9, 3)))


def test_fixed_region_is_geodesic(head):
    from emotional_avatar.deform import fixed_by_distance

    V, F = head.vertices, mesh_triangles(head)
    H = front_handles(head, 20, seed=6)
    radius = 0.4
    fixed = fixed_by_distance(V, F, H, radius)
    euclid = np.min(np.linalg.norm(V[:, None, :] - V[H][None, :, :], axis=2), axis=1)
    is_fixed = np.zeros(len(V), bool)
    is_fixed[fixed] = True
    assert np.all(is_fixed[euclid > radius])          # geodesic distance is never shorter
    assert np.any(is_fixed & (euclid < 0.8 * radius))  # across a fold (lips, nostrils, ears) it is longer
    assert not np.any(is_fixed[H])


@pytest.mark.parametrize("radius,compact", [(0.15, True), (5.0, False)])
def test_rows_and_full_matrix_agree(head, radius, compact):
    H = front_handles(head, 30, seed=8)
    basis = DeformationBasis().fit(head, H, fixed_radius=radius)
    # a large still region stores only the moving rows; a small one stores all (one product per frame)
    assert (len(basis.stored_rows_) < head.n_vertices) == compact
    full = basis.full_matrix()
    assert full.shape == (head.n_vertices, 30) and np.all(full[basis.fixed_] == 0)
    pick = np.concatenate([H[:5], basis.fixed_[:5], [0, 1, 2]]).astype(np.int64)
    np.testing.assert_array_equal(basis.rows(pick), full[pick].astype(np.float64))
    u_h = np.random.default_rng(9).normal(size=(30, 3)).astype(np.float32)
    np.testing.assert_allclose(full @ u_h, basis.apply(u_h), atol=1e-6)
