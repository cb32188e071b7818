"""Keyframe reduction keeps the curve within its tolerance."""

import numpy as np

from emotional_avatar.animation.keys import reduce_keys


def _interpolated(frames, values, kept):
    return np.interp(frames, frames[kept], values[kept])


def test_reduction_stays_within_tolerance_and_drops_keys():
    rng = np.random.default_rng(0)
    frames = np.arange(500, dtype=float)
    values = np.clip(np.cumsum(rng.normal(0, 0.02, 500)), 0, 1)           # a wandering weight
    for tolerance in (0.001, 0.01, 0.05):
        kept = reduce_keys(frames, values, tolerance)
        assert kept[0] == 0 and kept[-1] == 499
        assert np.abs(_interpolated(frames, values, kept) - values).max() <= tolerance + 1e-12
    assert len(reduce_keys(frames, values, 0.05)) < len(reduce_keys(frames, values, 0.001)) < 500


def test_a_straight_ramp_needs_two_keys_and_zero_tolerance_keeps_all():
    frames = np.arange(10.0)
    assert list(reduce_keys(frames, 0.1 * frames, 1e-9)) == [0, 9]
    assert len(reduce_keys(frames, np.sin(frames), 0.0)) == 10
