"""The head-turn weights (animation/neck.py): 1 on the head, smoothstep down the neck to 0 at the cut."""

import numpy as np
import pytest
import scipy.sparse as sp

from emotional_avatar.animation.neck import (CHIN, FOREHEAD, follower_weights, head_up, neck_weights,
                                             rigid_weight, smoothstep)
from emotional_avatar.animation.rig import neck_pivot
from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.avatar.default import boundary_vertices
from emotional_avatar.handles.layout import HANDLE_LANDMARKS
from emotional_avatar.templates.avatar import default_handle_vertices


@pytest.fixture(scope="module")
def head():
    """(vertices, handle positions, cut indices) of the default avatar (decimetres, +Y up)."""
    mesh = load_default_avatar().head
    return mesh.vertices, mesh.vertices[default_handle_vertices(mesh.n_vertices)], boundary_vertices(mesh)


def _weights(vertices, handles, boundary):
    return neck_weights(vertices, neck_pivot(vertices), handles, boundary)


def test_smoothstep_is_flat_at_both_ends():
    x = np.array([-1.0, 0.0, 0.5, 1.0, 2.0])
    assert np.allclose(smoothstep(x), [0, 0, 0.5, 1, 1])
    eps = 1e-4
    assert smoothstep(np.array([eps]))[0] < 1e-7 and 1 - smoothstep(np.array([1 - eps]))[0] < 1e-7


def test_the_default_head_turns_whole_and_its_neck_fades_to_the_cut(head):
    vertices, handles, boundary = head
    w = _weights(vertices, handles, boundary)
    assert w.min() >= 0 and w.max() <= 1
    chin = handles[list(HANDLE_LANDMARKS).index(CHIN), 1]
    assert (w[vertices[:, 1] >= chin + 0.02] == 1).all()            # the head, above the chin line (2 mm)
    assert (w[boundary] == 0).all()                                  # the neck cut stays put
    neck = (vertices[:, 1] > 0.05) & (vertices[:, 1] < chin - 0.05)
    assert ((w[neck] > 0) & (w[neck] < 1)).all()                     # the neck bends: neither still nor rigid
    heights = np.linspace(0, chin, 8)                                # and the fade rises with the height
    mean = [w[np.abs(vertices[:, 1] - h) < 0.04].mean() for h in heights[1:-1]]
    assert np.all(np.diff(mean) > 0), mean
    assert np.allclose(head_up(handles), [0, 1, 0], atol=0.05)


def test_units_and_frames_do_not_change_the_weights(head):
    """Centimetres and Z-up with an offset (a foreign head) give the default head's weights."""
    vertices, handles, boundary = head
    expected = _weights(vertices, handles, boundary)
    turn = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float)      # +Y up -> +Z up
    moved = lambda p: 10.0 * p @ turn.T + np.array([3.0, -7.0, 150.0])   # noqa: E731
    pivot = moved(neck_pivot(vertices))
    assert np.allclose(neck_weights(moved(vertices), pivot, moved(handles), boundary), expected, atol=1e-9)


def test_a_face_only_mask_turns_whole(head):
    vertices, handles, _ = head
    chin = handles[list(HANDLE_LANDMARKS).index(CHIN), 1]
    mask = vertices[vertices[:, 1] >= chin - 0.01]
    assert (neck_weights(mask, neck_pivot(mask), handles) == 1).all()


def _bust():
    """A synthetic bust (+Y up): a neck cylinder (radius 1, y 0..3) on shoulders 8 wide, a head above."""
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    neck = np.concatenate([ring + [0, y, 0] for y in np.linspace(0, 3, 13)])
    shoulders = np.concatenate([r * ring + [0, y, 0] for r in np.linspace(1.5, 4.0, 6) for y in (-1.0, -0.5, 0.0)])
    skull = np.concatenate([2 * ring + [0, y, 0] for y in np.linspace(3, 7, 9)])
    vertices = np.concatenate([neck, shoulders, skull])
    handles = np.zeros((len(HANDLE_LANDMARKS), 3))
    order = list(HANDLE_LANDMARKS)
    handles[order.index(CHIN)] = [0, 3.0, 2.0]
    handles[order.index(FOREHEAD)] = [0, 6.5, 2.0]
    return vertices, handles, len(neck), len(shoulders)


def test_shoulders_stay_while_the_neck_bends():
    vertices, handles, n_neck, n_shoulders = _bust()
    pivot = np.array([0.0, -1.0, 0.0])
    w = neck_weights(vertices, pivot, handles)
    shoulders = w[n_neck:n_neck + n_shoulders]
    far = np.linalg.norm(vertices[n_neck:n_neck + n_shoulders][:, [0, 2]], axis=1) > 2.5
    assert (shoulders[far] == 0).all()
    mid_neck = w[:n_neck][np.isclose(vertices[:n_neck, 1], 1.5)]
    assert (mid_neck > 0.2).all() and (mid_neck < 0.9).all()
    assert (w[n_neck + n_shoulders:] == 1).all()                    # the head


def test_an_accessory_takes_the_weights_of_the_skin_it_is_bound_to():
    face = np.array([0.0, 0.5, 1.0, 1.0])
    selection = sp.csr_matrix(np.array([[1, 0, 0, 0], [0, 0.5, 0.5, 0], [0, 0, 0, 1.0]]))   # 3 LD points
    spread = lambda ld: np.array([ld[0], ld[1], ld[2], 0.5 * (ld[1] + ld[2]), 1.2 * ld[2]])   # noqa: E731
    assert np.allclose(follower_weights(face, selection, spread), [0, 0.75, 1, 0.875, 1])      # clipped to 1
    assert rigid_weight(face, selection) == pytest.approx((0 + 0.75 + 1) / 3)
