"""Neighbouring handles never cross (emotional_avatar/animation/crossing.py), on the default head and on a
layout where FaceMesh put each brow's upper and lower edge 3 mm apart (8.8 mm on the default head)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from emotional_avatar.animation.crossing import MIN_RATIO, limit_compression, neighbour_pairs
from emotional_avatar.animation.defaults import expression_library
from emotional_avatar.animation.displacements import to_avatar
from emotional_avatar.animation.patterns import avatar_patterns, shape_key_offsets
from emotional_avatar.animation.rig import AvatarRig
from emotional_avatar.avatar.default import load_default_avatar
from emotional_avatar.deform import quality
from emotional_avatar.handles import HANDLE_LANDMARKS
from emotional_avatar.handles.fixed import auto_fixed
from emotional_avatar.mesh import PolyMesh

#: FaceMesh brow landmarks: (lower edge, upper edge) at the same place along each brow
BROW_EDGES = ((65, 66), (295, 296))


def _ratios(rest, pattern, pairs):
    segment = rest[pairs[:, 1]] - rest[pairs[:, 0]]
    along = ((pattern[pairs[:, 1]] - pattern[pairs[:, 0]]) * segment).sum(axis=1)
    return 1.0 + along / (segment * segment).sum(axis=1)


@pytest.fixture(scope="module")
def head():
    """The default head, its triangles split once at their midpoints (libigl, the test-only oracle): the shape
    unchanged, vertices about 2 mm apart at the brows, so a handle can sit 3 mm from another."""
    import igl

    default = load_default_avatar().head
    V, F = igl.upsample(default.vertices, default.triangulate()[0].astype(np.int64))
    return PolyMesh.from_triangles(V, F)


def _thin_brows(V: np.ndarray, handles: np.ndarray) -> np.ndarray:
    """Each brow's upper-edge handle moved onto the skin vertex nearest 3 mm from its lower-edge handle, up and
    out along the brow, where FaceMesh placed it on a decimated and subdivided default head (bench/setup_speed.py's
    "subdivided": (-0.024, 0.0176, -0.0068) dm from landmark 65 to 66)."""
    index = {int(k): i for i, k in enumerate(HANDLE_LANDMARKS)}
    moved = handles.copy()
    tree = cKDTree(V)
    for lower, upper in BROW_EDGES:
        a = V[handles[index[lower]]]
        moved[index[upper]] = tree.query(a + [0.024 * np.sign(a[0]), 0.0176, -0.0068])[1]
    return moved


def test_the_default_heads_patterns_pass_unchanged():
    library = expression_library()
    rest = library.sets["angry"].neutral
    pairs = neighbour_pairs(rest)
    for name, displacement_set in library.sets.items():
        peak = to_avatar(displacement_set, rest).peak
        limited, moved = limit_compression(rest, peak, pairs)
        assert moved == 0 and np.array_equal(limited, peak), name
        assert _ratios(rest, peak, pairs).min() > MIN_RATIO


def test_brow_edges_set_close_together_no_longer_cross_or_fold(head):
    """Angry lowers each brow's upper edge 3.5 mm more than its lower one: 3 mm apart, the two cross and the skin
    between them folds; limited, they keep 0.2 of their distance and nothing folds."""
    library = expression_library()
    V, T = head.vertices, head.triangulate()[0]
    handles = _thin_brows(V, cKDTree(V).query(library.sets["angry"].neutral)[1])
    rest = V[handles]
    pairs = neighbour_pairs(rest)
    raw = to_avatar(library.sets["angry"], rest).peak
    assert _ratios(rest, raw, pairs).min() < 0, "unlimited, the brow edges pass through each other"
    limited = avatar_patterns(library, rest)["EA angry"]
    assert _ratios(rest, limited, pairs).min() >= MIN_RATIO - 1e-9
    changed = np.flatnonzero(np.abs(limited - raw).max(axis=1) > 0)
    assert 0 < len(changed) <= 8, "only the crossing handles and their neighbours move"
    rig = AvatarRig.create(head, handles, np.setdiff1d(auto_fixed(V, T, handles), handles))
    basis = rig.fit_basis(head)
    folds = {name: len(quality.inverted_triangles(V, V + offset, T))
             for name, offset in shape_key_offsets(basis, {"raw": raw, "limited": limited}).items()}
    assert folds["raw"] > 0 and folds["limited"] == 0, folds
