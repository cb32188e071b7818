"""One Euro filter on real landmarks: less jitter on the still segment, bounded lag, a working switch."""

from __future__ import annotations

import numpy as np

from emotional_avatar.landmarks.smoothing import OneEuroFilter
from trackdata import SMILE, landmarks


def _jitter(series):
    """Mean second difference (pixels) of the points: frame-to-frame shake, not the slow head drift."""
    return float(np.linalg.norm(np.diff(series[..., :2], n=2, axis=0), axis=-1).mean())


def _run(filt, series, fps=30.0):
    return np.array([filt(x, i / fps) for i, x in enumerate(series)])


def test_less_jitter_on_the_still_segment():
    still = landmarks(SMILE)[:17]                   # labelled neutral and still
    smoothed = _run(OneEuroFilter(min_cutoff=1.0, beta=0.05), still)
    # the tracker's two-crop average already halves part of the shake (0.50 -> 0.36 px, see
    # test_landmarks_tracking); the filter takes off a third of what is left
    assert _jitter(smoothed) < 0.7 * _jitter(still)


def test_switched_off_is_the_identity_and_reset_restarts():
    marks = landmarks(SMILE)[:10]
    off = OneEuroFilter(enabled=False)
    assert np.array_equal(_run(off, marks), marks)
    on = OneEuroFilter()
    _run(on, marks)
    on.reset()
    assert np.array_equal(on(marks[5], 100.0), marks[5])


def test_lag_on_the_smile_onset_is_small():
    marks = landmarks(SMILE)
    smoothed = _run(OneEuroFilter(min_cutoff=1.0, beta=0.05), marks)
    width = np.linalg.norm(marks[:, 61, :2] - marks[:, 291, :2], axis=1)
    width_s = np.linalg.norm(smoothed[:, 61, :2] - smoothed[:, 291, :2], axis=1)
    half = (width[:15].mean() + width[25:60].mean()) / 2
    lag = int(np.argmax(width_s > half) - np.argmax(width > half))
    assert 0 <= lag <= 3                            # at most 0.1 s at 30 fps
