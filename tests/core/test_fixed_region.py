"""The region Avatar Set-up holds still (emotional_avatar/handles/fixed.py), on the default head and on a mask
cut from it: a neck or a mask's rim is held, a mouth bag cut off behind the lips is not."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from emotional_avatar.animation.defaults import expression_library
from emotional_avatar.avatar.default import load_default_avatar
from emotional_avatar.deform.quality import boundary_loops
from emotional_avatar.handles.fixed import auto_fixed

#: the foreign-head suite's mask (tests/heads/foreign.py): in front of z = 0.6 dm, between these heights
MASK_FRONT_Z, MASK_HEIGHTS = 0.6, (0.35, 2.2)


@pytest.fixture(scope="module")
def default_head():
    return load_default_avatar().head


def _handles_on(V: np.ndarray) -> np.ndarray:
    """The default handle points (the neutral the shipped sets were measured on), each on its nearest vertex."""
    return cKDTree(V).query(expression_library().sets["happy"].neutral)[1]


def _loops_by_height(V, T):
    """Boundary loops, lowest centre first."""
    return sorted(boundary_loops(T), key=lambda loop: V[loop, 1].mean())


def test_the_default_heads_neck_cut_is_held_and_the_face_is_free(default_head):
    V, T = default_head.vertices, default_head.triangulate()[0]
    fixed = auto_fixed(V, T, _handles_on(V))
    neck = _loops_by_height(V, T)[0]
    assert np.isin(neck, fixed).all(), "the neck cut never moves"
    handles = _handles_on(V)
    assert not np.isin(handles, fixed).any(), "no handle is held still"


def test_a_masks_rim_is_held_but_its_mouth_bag_cut_moves_with_the_lips(default_head):
    v = default_head.vertices
    inside = (v[:, 2] > MASK_FRONT_Z) & (v[:, 1] > MASK_HEIGHTS[0]) & (v[:, 1] < MASK_HEIGHTS[1])
    mask, _ = default_head.submesh(np.logical_and.reduceat(inside[default_head.corner_verts],
                                                           default_head.loop_starts))
    V, T = mask.vertices, mask.triangulate()[0]
    loops = boundary_loops(T)
    assert len(loops) == 2, "the rim all round, and where the bag behind the lips was cut off"
    rim, bag = sorted(loops, key=lambda loop: -np.ptp(V[loop, 1]))       # the rim spans the face's height
    fixed = auto_fixed(V, T, _handles_on(V))
    assert V[bag, 2].max() < V[_handles_on(V), 2].max() - 0.3, "the bag's cut lies deep behind the lips"
    assert not np.isin(bag, fixed).any(), "held still, the bag's cut folded the lips open wide (4 triangles)"
    assert np.isin(rim, fixed).mean() > 0.3, "the rim is a cut: held, except beside the jaw's and brows' handles"
