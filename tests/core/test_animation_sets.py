"""Displacement sets, their storage and retargeting, and the shipped defaults."""

import json

import numpy as np
import pytest

from emotional_avatar.animation import EXPRESSIONS
from emotional_avatar.animation.defaults import DEFAULT_SETS_PATH, author_default_sets, load_default_sets
from emotional_avatar.animation.displacements import (DisplacementSet, from_landmarks, load_sets,
                                                      read_document, save_sets, to_avatar)
from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.handles.layout import HANDLE_LANDMARKS

HANDLE = {landmark: k for k, landmark in enumerate(HANDLE_LANDMARKS)}


@pytest.fixture(scope="module")
def defaults():
    return load_default_sets()


def test_shipped_defaults_are_reproducible_from_their_provenance(defaults):
    """The JSON is what author_default_sets gives for the handle vertices it records."""
    sets, details = defaults
    handles = read_document(DEFAULT_SETS_PATH)["provenance"]["handle_vertices"]
    again, again_details = author_default_sets(load_default_avatar(), np.array(handles))
    for name in EXPRESSIONS:
        assert np.allclose(again[name].frames, sets[name].frames, atol=2e-6)
    for name in details:
        assert np.allclose(again_details[name], details[name], atol=2e-6)


def test_default_sets_move_the_face_as_the_expressions_do(defaults):
    sets, details = defaults
    up = lambda name, landmark: sets[name].peak[HANDLE[landmark], 1]            # noqa: E731 (+y is up)
    assert up("happy", 61) > 0.05 and up("happy", 291) > 0.05                  # mouth corners rise
    assert up("sad", 61) < -0.02 and up("sad", 291) < -0.02                    # ... and fall
    assert up("surprised", 105) > 0.02 and up("surprised", 152) < -0.1         # brows up, jaw drops
    assert up("angry", 107) < -0.03                                            # inner brow lowered ...
    assert sets["angry"].peak[HANDLE[107], 0] > 0 > sets["angry"].peak[HANDLE[336], 0]   # ... and drawn in
    for s in sets.values():                                                    # neutral -> peak, smoothly
        assert np.allclose(s.frames[0], 0) and len(s.frames) == 11
        steps = np.linalg.norm(np.diff(s.frames, axis=0), axis=(1, 2))
        assert steps.max() < 0.5 * np.linalg.norm(s.peak)
    assert set(details) == {"brow_narrow", "mouth_open"}
    assert np.abs(details["brow_narrow"][[HANDLE[61], HANDLE[152]]]).max() == 0  # a brow detail moves only brows


def test_retargeting_undoes_a_similarity(defaults):
    sets, _ = defaults
    angle = np.radians(30)
    rotation = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    happy = sets["happy"]
    other_face = 2.5 * happy.neutral @ rotation.T + [1.0, -2.0, 0.5]
    moved = to_avatar(happy, other_face)
    assert np.allclose(moved.frames, 2.5 * happy.frames @ rotation.T, atol=1e-9)


def test_recorded_set_from_landmarks():
    rng = np.random.default_rng(0)
    landmarks = rng.normal(size=(5, 468, 3))
    recorded = from_landmarks("happy", landmarks, "test")
    assert np.allclose(recorded.frames[3], landmarks[3, HANDLE_LANDMARKS] - landmarks[0, HANDLE_LANDMARKS])
    with pytest.raises(InvalidInputError):
        from_landmarks("happy", landmarks[:1], "one frame is not a motion")


def test_storage_round_trip_and_validation(tmp_path, defaults):
    sets, details = defaults
    path = tmp_path / "sets.json"
    save_sets(path, sets, details, provenance={"how": "test"})
    again, again_details = load_sets(path)
    assert np.allclose(again["sad"].frames, sets["sad"].frames, atol=1e-6)
    doc = json.loads(path.read_text())
    doc["sets"]["happy"]["frames"][0][0] = [1.0, 2.0]          # a broken row
    path.write_text(json.dumps(doc))
    with pytest.raises(InvalidInputError, match="malformed"):
        load_sets(path)
    path.write_text("{not json")
    with pytest.raises(InvalidInputError, match="cannot read"):
        load_sets(path)
    doc["format"] = "something else"
    path.write_text(json.dumps(doc))
    with pytest.raises(InvalidInputError, match="not an Emotional Avatar"):
        load_sets(path)
    with pytest.raises(InvalidInputError, match="NaN"):
        DisplacementSet("happy", np.full((100, 3), np.nan), np.zeros((2, 100, 3)), "bad")
