"""Head pose: Umeyama alignment on real landmarks recovers known similarities."""

from __future__ import annotations

import numpy as np
import pytest

from emotional_avatar.landmarks.pose import (align_to_neutral, head_rotation, to_euler_degrees, to_quaternion,
                                             umeyama)
from trackdata import SMILE, landmarks


def _rotation(pitch, yaw, roll):
    a, b, c = np.radians([pitch, yaw, roll])
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_umeyama_recovers_a_similarity_of_real_landmarks():
    neutral = landmarks(SMILE)[0]
    r = _rotation(10, -25, 5)
    moved = 1.7 * (neutral - neutral.mean(0)) @ r.T + np.array([40.0, -12.0, 3.0])
    fit = umeyama(moved, neutral)
    assert np.allclose(fit.apply(moved), neutral, atol=1e-6)
    assert fit.scale == pytest.approx(1 / 1.7)


def test_head_rotation_is_reported_in_degrees_and_as_quaternion():
    neutral = landmarks(SMILE)[0]
    r = _rotation(10, -25, 5)
    centre = neutral.mean(0)
    turned = (neutral - centre) @ r.T + centre
    aligned, fit = align_to_neutral(turned, neutral)
    assert np.abs(aligned - neutral).max() < 1e-6
    assert to_euler_degrees(head_rotation(fit)) == pytest.approx([10, -25, 5], abs=1e-6)
    q = to_quaternion(head_rotation(fit))
    assert np.linalg.norm(q) == pytest.approx(1) and q[0] > 0
    half = np.arccos(q[0])
    assert np.degrees(2 * half) == pytest.approx(np.degrees(np.arccos((np.trace(r) - 1) / 2)), abs=1e-6)


def test_expression_does_not_move_the_rigid_fit():
    marks = landmarks(SMILE)
    _, fit = align_to_neutral(marks[40], marks[0])          # a broad smile against the neutral
    assert np.abs(to_euler_degrees(head_rotation(fit))).max() < 8
    assert 0.9 < fit.scale < 1.1
