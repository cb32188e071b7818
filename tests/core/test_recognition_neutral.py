"""Neutral adaptation (issue 19, cross-session): the running neutral follows the session's own neutral face,
and a held expression cannot drag it along."""

from __future__ import annotations

import numpy as np

from emotional_avatar.expression import CLASSES
from emotional_avatar.expression.features import features, make_neutral
from emotional_avatar.expression.neutral_adaptation import NeutralAdaptation
from emotional_avatar.landmarks import indices as ix
from trackdata import SMILE, landmarks

NEUTRAL = np.eye(len(CLASSES))[CLASSES.index("neutral")] * 0.9 + 0.02


def _shifted_base(marks):
    """The man's neutral as if recorded another day: the inner brows placed 1.5% of the eye span lower."""
    base = marks[0:8].copy()
    span = np.linalg.norm(base[0, ix.RIGHT_EYE_OUTER] - base[0, ix.LEFT_EYE_OUTER])
    for i in (ix.RIGHT_BROW_INNER, ix.LEFT_BROW_INNER):
        base[:, i, 1] += 0.015 * span           # image y grows downwards
    return make_neutral(base)


def test_the_running_neutral_recentres_a_shifted_calibration_neutral():
    marks = landmarks(SMILE)
    base = _shifted_base(marks)
    adaptation = NeutralAdaptation(base, rate=0.05)
    brow = 0                                       # inner_brow_raise_r
    before = np.mean([features(m, base)[0][brow] for m in marks[9:17]])
    for _ in range(10):
        for m in marks[9:17]:
            assert adaptation.update(m, NEUTRAL)
    after = np.mean([features(m, adaptation.neutral)[0][brow] for m in marks[9:17]])
    assert abs(before) > 0.007 and abs(after) < 0.4 * abs(before), (before, after)   # 0.0096 -> 0.0003
    adaptation.reset()
    assert adaptation.neutral is base and adaptation.frames == 0


def test_a_smile_misread_as_neutral_does_not_move_the_neutral_far():
    marks = landmarks(SMILE)
    base = make_neutral(marks[0:8])
    adaptation = NeutralAdaptation(base, rate=0.05)
    for _ in range(20):
        for m in marks[30:60]:                     # a broad smile, said to be neutral
            adaptation.update(m, NEUTRAL)
    moved = np.abs(adaptation.neutral.measures - base.measures).max() / base.size
    assert moved <= adaptation.max_shift + 1e-9
    smile = np.mean([features(m, adaptation.neutral)[0][16] for m in marks[30:60]])    # lip_corner_up_r
    assert smile > 0.02                            # still read as a smile against the adapted neutral
    # frames the classifier does not call neutral are never taken in
    assert not NeutralAdaptation(base).update(marks[40], np.eye(len(CLASSES))[CLASSES.index("happy")])
