"""Named features on real footage: zero on the neutral, the right signs on a real smile, size-invariant."""

from __future__ import annotations

import numpy as np
import pytest

from emotional_avatar.errors import InvalidInputError
from emotional_avatar.expression.features import FEATURE_NAMES, FEATURES, as_dict, features, make_neutral
from trackdata import SMILE, landmarks, segment_labels


def test_every_feature_is_named_with_its_action_units():
    assert len(FEATURE_NAMES) == len(set(FEATURE_NAMES)) == 24
    assert all(f[1].startswith("AU") for f in FEATURES)
    for au in ("AU1", "AU2", "AU4", "AU5", "AU6", "AU7", "AU9", "AU12", "AU15", "AU20", "AU23", "AU25", "AU26"):
        assert any(au in f[1] for f in FEATURES), au


def test_neutral_against_itself_is_zero():
    marks = landmarks(SMILE)
    neutral = make_neutral(marks[0])
    values, _ = features(marks[0], neutral)
    assert np.abs(values).max() < 1e-9


def test_real_smile_raises_the_lip_corners_and_widens_the_mouth():
    marks = landmarks(SMILE)
    labels = segment_labels(SMILE)
    neutral = make_neutral(marks[:8])
    X = np.array([features(m, neutral)[0] for m in marks])
    happy, calm = X[labels == "happy"], X[8:17]
    f = {name: i for i, name in enumerate(FEATURE_NAMES)}
    assert happy[:, f["mouth_width"]].mean() > 0.1
    assert happy[:, f["lip_corner_up_r"]].mean() > 0.03 and happy[:, f["lip_corner_up_l"]].mean() > 0.03
    assert happy[:, f["eye_open_r"]].mean() < 0                 # the eyes narrow in a Duchenne smile (AU6)
    assert np.abs(calm).max() < 0.03                             # held-out neutral frames stay near zero


def test_features_do_not_depend_on_face_size_or_head_pose():
    marks = landmarks(SMILE)
    neutral = make_neutral(marks[0])
    a, b = np.radians(15), np.radians(-20)
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]) @ \
        np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    moved = 0.5 * marks[40] @ rot.T + 100
    assert np.allclose(features(moved, neutral)[0], features(marks[40], neutral)[0], atol=1e-9)
    assert set(as_dict(features(marks[40], neutral)[0])) == set(FEATURE_NAMES)


def test_bad_neutral_is_rejected():
    with pytest.raises(InvalidInputError):
        make_neutral(np.zeros((10, 3)))
    with pytest.raises(InvalidInputError):
        make_neutral(np.full((468, 3), np.nan))


def test_action_unit_pooling_averages_each_side_once():
    from emotional_avatar.expression.units import AU_MEASURES, AU_NAMES, au_matrix, to_au

    m = au_matrix()
    assert m.shape == (len(FEATURE_NAMES), len(AU_NAMES))
    assert np.allclose(m.sum(axis=0), 1.0)                      # each AU is an average
    used = {name for names in AU_MEASURES.values() for name in names}
    assert used == set(FEATURE_NAMES)                             # every named feature feeds one AU
    assert ((m > 0).sum(axis=1) == 1).all()
    x = np.zeros(len(FEATURE_NAMES))
    x[FEATURE_NAMES.index("lip_corner_up_r")], x[FEATURE_NAMES.index("lip_corner_up_l")] = 0.04, 0.02
    assert to_au(x)[0, AU_NAMES.index("AU12/15_lip_corner")] == pytest.approx(0.03)
