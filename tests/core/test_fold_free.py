"""Set-up stiffens the shell only where a key folds the skin (emotional_avatar/animation/fold_free.py)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from emotional_avatar.animation.defaults import expression_library
from emotional_avatar.animation.fold_free import fit_fold_free, folded_keys
from emotional_avatar.animation.patterns import avatar_patterns, shape_key_offsets
from emotional_avatar.animation.rig import AvatarRig
from emotional_avatar.avatar.default import load_default_avatar
from emotional_avatar.handles.fixed import auto_fixed


@pytest.fixture(scope="module")
def default_rig():
    """The default head with its handles on the vertices nearest the shipped sets' neutral, and its patterns."""
    head = load_default_avatar().head
    library = expression_library()
    V, T = head.vertices, head.triangulate()[0]
    handles = cKDTree(V).query(library.sets["happy"].neutral)[1]
    rig = AvatarRig.create(head, handles, np.setdiff1d(auto_fixed(V, T, handles), handles))
    return head, rig, avatar_patterns(library, V[handles])


def test_a_head_whose_keys_fold_nothing_keeps_the_default_shell(default_rig):
    head, rig, patterns = default_rig
    fit = fit_fold_free(rig, head, patterns)
    assert not fit.stiffened and fit.rig.ks == 0.1 and fit.first_folds == fit.folds == {}
    plain = shape_key_offsets(rig.fit_basis(head), patterns)
    assert all(np.array_equal(fit.offsets[name], plain[name]) for name in plain)


def test_keys_that_fold_are_fitted_again_stiffer_and_the_rig_keeps_the_stiffness(default_rig):
    """Every key exaggerated 1.5 times folds the default head's skin at ks 0.1 (angry, mouth open); a
    stiffer shell folds fewer, and a basis rebuilt from the stored rig is the one the keys came from."""
    head, rig, patterns = default_rig
    exaggerated = {name: 1.5 * pattern for name, pattern in patterns.items()}
    fit = fit_fold_free(rig, head, exaggerated)
    assert fit.first_folds == folded_keys(head, shape_key_offsets(rig.fit_basis(head), exaggerated))
    assert fit.first_folds and fit.stiffened and fit.rig.ks > rig.ks
    assert sum(fit.folds.values()) < sum(fit.first_folds.values())
    assert fit.folds == folded_keys(head, fit.offsets)
    stored = AvatarRig.from_json(fit.rig.to_json())
    assert stored.ks == fit.rig.ks
    np.testing.assert_allclose(stored.fit_basis(head).matrix_, fit.basis.matrix_, atol=1e-6)
    assert rig.ks == 0.1, "the caller's rig is left as it was"
