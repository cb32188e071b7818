"""Cotangent Laplacian and mass matrix: libigl oracle on the real mesh, identities, bad geometry."""

import igl
import numpy as np
import pytest
import scipy.sparse as sp

from emotional_avatar.deform import cotangent_laplacian, mass_matrix, mesh_triangles, components
from emotional_avatar.errors import InvalidInputError

from bad_meshes import bad_mesh


def test_cotangent_matches_libigl_on_makehuman(base_mesh):
    V, F = base_mesh.vertices, mesh_triangles(base_mesh)
    L = cotangent_laplacian(V, F)
    assert isinstance(L, sp.csc_matrix) and L.shape == (len(V), len(V)) and L.dtype == np.float64
    reference = igl.cotmatrix(V, F)
    assert abs(L + reference).max() < 1e-9 * abs(reference).max()


@pytest.mark.parametrize("kind,igl_kind", [("voronoi", igl.MASSMATRIX_TYPE_VORONOI),
                                           ("barycentric", igl.MASSMATRIX_TYPE_BARYCENTRIC)])
def test_mass_matches_libigl_on_makehuman(base_mesh, kind, igl_kind):
    V, F = base_mesh.vertices, mesh_triangles(base_mesh)
    M = mass_matrix(V, F, kind).diagonal()
    reference = igl.massmatrix(V, F, igl_kind).diagonal()
    np.testing.assert_allclose(M, reference, rtol=1e-10, atol=1e-14)


def test_identities_on_makehuman(base_mesh):
    V, F = base_mesh.vertices, mesh_triangles(base_mesh)
    L = cotangent_laplacian(V, F)
    assert abs(L - L.T).max() == 0
    assert np.abs(L @ np.ones(len(V))).max() < 1e-10
    # Dirichlet energy of random fields is non-negative (PSD)
    X = np.random.default_rng(1).normal(size=(len(V), 8))
    assert np.all(np.einsum("ij,ij->j", X, L @ X) > 0)
    # total Voronoi area equals the surface area
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    assert mass_matrix(V, F).diagonal().sum() == pytest.approx(area, rel=1e-12)


def test_bad_geometry_is_finite_and_psd():
    mesh = bad_mesh()
    V, F = mesh.vertices, mesh_triangles(mesh)
    L = cotangent_laplacian(V, F)
    M = mass_matrix(V, F)
    assert np.all(np.isfinite(L.data)) and np.all(np.isfinite(M.diagonal()))
    assert np.linalg.eigvalsh(L.toarray()).min() > -1e-9 * abs(L).max()
    assert L[12].nnz == 0 and M.diagonal()[12] == 0        # loose vertex: empty row, no mass
    assert len(np.unique(components(len(V), F))) == 3        # main piece, zero-area piece, loose vertex


def test_rejects_out_of_range_triangles():
    with pytest.raises(InvalidInputError):
        cotangent_laplacian(np.zeros((3, 3)), np.array([[0, 1, 3]]))
