"""Closest points, signed distance and similarity transforms."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from emotional_avatar.accessories import Similarity, Surface, umeyama
from emotional_avatar.geometry.closest import closest_on_triangles
from emotional_avatar.deform import mesh_triangles
from emotional_avatar.errors import InvalidInputError

from makehuman_head import head_cut


def test_closest_on_triangles_beats_dense_sampling():
    rng = np.random.default_rng(0)
    A, B, C, P = (rng.normal(size=(3000, 3)) for _ in range(4))
    bary = closest_on_triangles(P, A, B, C)
    assert bary.min() >= -1e-12 and np.allclose(bary.sum(axis=1), 1)
    found = np.linalg.norm(bary[:, :1] * A + bary[:, 1:2] * B + bary[:, 2:] * C - P, axis=1)
    best = np.full(len(P), np.inf)
    for w in rng.dirichlet([1, 1, 1], size=300):
        best = np.minimum(best, np.linalg.norm(w[0] * A + w[1] * B + w[2] * C - P, axis=1))
    assert np.all(found <= best + 1e-12)


def test_degenerate_triangles_are_finite():
    P = np.array([[0.0, 1, 0], [2, 0, 0], [0, 0, 0]])
    A = np.zeros((3, 3))
    B = np.array([[1.0, 0, 0], [1, 0, 0], [0, 0, 0]])
    bary = closest_on_triangles(P, A, B, 2 * B)          # collinear and collapsed triangles
    assert np.all(np.isfinite(bary))
    np.testing.assert_allclose(bary @ np.zeros(3), 0)


def test_signed_distance_on_the_head(makehuman_dir):
    _, head, _ = head_cut(makehuman_dir)
    surface = Surface(head.vertices, mesh_triangles(head))
    rng = np.random.default_rng(1)
    pick = rng.choice(head.n_vertices, 300, replace=False)
    # on the cheeks, forehead and scalp (not the ears or lips, where surfaces fold close together)
    pick = pick[np.abs(head.vertices[pick, 0]) < 0.5]
    out = surface.V[pick] + 0.02 * surface.normals[pick]
    inside = surface.V[pick] - 0.02 * surface.normals[pick]
    assert np.mean(surface.closest(out).signed_distance > 0) > 0.95
    assert np.mean(surface.closest(inside).signed_distance < 0) > 0.95
    np.testing.assert_allclose(np.abs(surface.closest(surface.V[pick]).signed_distance), 0, atol=1e-12)


def test_umeyama_recovers_a_similarity():
    rng = np.random.default_rng(2)
    X = rng.normal(size=(40, 3))
    truth = Similarity(1.7, Rotation.random(random_state=3).as_matrix(), np.array([1.0, -2, 0.5]))
    fit = umeyama(X, truth.apply(X))
    assert fit.scale == pytest.approx(1.7) and np.allclose(fit.rotation, truth.rotation)
    np.testing.assert_allclose(fit.inverse().apply(truth.apply(X)), X, atol=1e-12)
    np.testing.assert_allclose(truth.then(fit.inverse()).apply(X), X, atol=1e-12)
    # mirror images are not rotations: the fit stays a proper rotation
    assert np.linalg.det(umeyama(X, X * [-1, 1, 1]).rotation) == pytest.approx(1.0)
    assert Similarity.from_dict(truth.to_dict()).apply(X) == pytest.approx(truth.apply(X))


@pytest.mark.parametrize("points", [np.zeros((2, 3)), np.outer(np.arange(5.0), [1, 2, 3])])
def test_umeyama_rejects_too_few_or_collinear(points):
    with pytest.raises(InvalidInputError):
        umeyama(points, points + 1)


def test_closest_matches_brute_force_on_the_head(makehuman_dir):
    _, head, _ = head_cut(makehuman_dir)
    V, F = head.vertices, mesh_triangles(head)
    surface = Surface(V, F)
    rng = np.random.default_rng(7)
    # points around the skin, from touching it to 1 dm away (hair, brims)
    pick = rng.choice(head.n_vertices, 150, replace=False)
    P = V[pick] + surface.normals[pick] * rng.uniform(-0.05, 1.0, size=(150, 1)) + rng.normal(scale=0.05, size=(150, 3))
    hit = surface.closest(P)
    brute = np.empty(len(P))
    for i, p in enumerate(P):
        q = np.repeat(p[None], len(F), axis=0)
        bary = closest_on_triangles(q, V[F[:, 0]], V[F[:, 1]], V[F[:, 2]])
        brute[i] = np.linalg.norm(np.einsum("ij,ijd->id", bary, V[F]) - q, axis=1).min()
    np.testing.assert_allclose(np.abs(hit.signed_distance), brute, atol=1e-12)
