"""Cotangent Laplacian and mass matrix: libigl oracle on the real mesh, identities, bad geometry."""

import igl
import numpy as np
import pytest
import scipy.sparse as sp

from emotional_avatar.deform import cotangent_laplacian, mass_matrix, mesh_triangles, components
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import PolyMesh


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


def bad_mesh():
    """A quad, a pentagon, a sliver, a needle, a zero-area triangle, a duplicated vertex, a repeated
    index and a loose vertex, in two components."""
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 1.5, 0],   # quad + pentagon cap
                  [2, 0, 0], [3, 0, 0], [2.5, 1e-13, 0],                     # sliver
                  [2, 0, 0],                                                  # duplicate of 5
                  [4, 0, 0], [4, 0, 0], [4, 0, 0],                            # zero area
                  [9, 9, 9]], dtype=float)                                    # loose
    polys = [[0, 1, 2, 3], [3, 2, 4, 4, 3][:4] + [0], [5, 6, 7], [8, 6, 7], [9, 10, 11], [1, 5, 8], [2, 2, 1]]
    return PolyMesh.from_polygons(V, polys)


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
