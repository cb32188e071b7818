"""Eyelids and gaze on real faces: the iris network, openness, gaze direction, the driver's blink and gaze keys."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from emotional_avatar.errors import MissingAssetError
from testdata import shared
from trackdata import SAD, SMILE, landmarks, tracker

#: frames of the crying-to-laughing video, checked on the eye crops: both eyes shut (crying), wide open
#: (looking up, then aside), looking to the image's left, looking to its right
SAD_CLOSED = range(30, 86)
SAD_OPEN = range(150, 240)
SAD_LOOKS_LEFT = range(146, 171)
SAD_LOOKS_RIGHT = (*range(190, 196), *range(226, 232), *range(298, 303))
#: the man in the smile video blinks once as his smile starts (frames 25-29, shut at 27)
SMILE_BLINK = 27


@functools.lru_cache(maxsize=None)
def iris_model():
    tracker()                                        # model-files check, one OpenCV thread
    from emotional_avatar.landmarks.iris import IrisModel

    return IrisModel()


@functools.lru_cache(maxsize=None)
def frames(video: str) -> tuple:
    from emotional_avatar.capture import VideoSource

    return tuple(frame.rgb for frame in VideoSource(shared("video", video)))


@functools.lru_cache(maxsize=None)
def readings(video: str) -> np.ndarray:
    """(n_frames, 2, 3) per eye (openness, yaw, pitch), the network on every frame."""
    from emotional_avatar.landmarks.eyes import read_eyes

    return np.array([read_eyes(iris_model(), rgb, marks) for rgb, marks in zip(frames(video), landmarks(video))])


def _photo(name: str) -> np.ndarray:
    import cv2

    return cv2.cvtColor(cv2.imread(str(shared("faces", "labelled", "faceapi", name))), cv2.COLOR_BGR2RGB)


@pytest.mark.parametrize("photo", ["neutral.jpg", "happy.jpg", "surprised.jpg", "sad.jpg"])
def test_irises_are_found_inside_the_eyes(photo):
    import cv2

    rgb = _photo(photo)
    result = tracker().process_image(rgb)
    assert result.face_found
    points = iris_model().run(rgb, result.landmarks)
    assert points.contour.shape == (2, 71, 3) and points.iris.shape == (2, 5, 3)
    for eye, (a, b) in enumerate(((33, 133), (362, 263))):
        lids = points.contour[eye, [*range(0, 9), *range(15, 8, -1)], :2].astype(np.float32)
        centre = points.iris[eye, 0, :2]
        assert cv2.pointPolygonTest(lids, tuple(float(v) for v in centre), False) > 0, (photo, eye)
        # the contour's corners are near FaceMesh's (the mirrored eye is mapped back the right way round); the
        # network places them better than FaceMesh on a wide-open eye, so only roughly
        width = np.linalg.norm(result.landmarks[a, :2] - result.landmarks[b, :2])
        corners = points.contour[eye, [0, 8] if eye == 0 else [8, 0], :2]
        assert np.linalg.norm(corners - result.landmarks[[a, b], :2], axis=1).max() < 0.3 * width


def test_both_eyes_in_one_batch_read_as_one_at_a_time():
    from emotional_avatar.landmarks.iris import eye_crop_maps

    model = iris_model()
    crops = model.crops(frames(SMILE)[0], eye_crop_maps(landmarks(SMILE)[0]))
    contour, iris = model.run_crops(crops)
    for eye in range(2):
        one_contour, one_iris = model.run_crops(crops[eye:eye + 1])
        np.testing.assert_allclose(contour[eye], one_contour[0], atol=1e-3)
        np.testing.assert_allclose(iris[eye], one_iris[0], atol=1e-3)


def test_openness_falls_when_the_eyes_close():
    openness = readings(SAD)[..., 0]
    closed, wide = openness[list(SAD_CLOSED)], openness[list(SAD_OPEN)]
    assert np.median(closed, axis=0).max() < 0.07
    assert np.median(wide, axis=0).min() > 0.22
    assert np.percentile(closed, 95) < np.percentile(wide, 5)
    # FaceMesh's own lid points hardly see it: why openness comes from the iris network
    marks = landmarks(SAD)
    lids = np.linalg.norm(marks[:, 159, :2] - marks[:, 145, :2], axis=1)
    lids /= np.linalg.norm(marks[:, 33, :2] - marks[:, 133, :2], axis=1)
    assert np.median(lids[list(SAD_CLOSED)]) > 0.8 * np.median(lids[list(SAD_OPEN)])


def test_gaze_reads_where_she_looks():
    yaw = readings(SAD)[..., 1].mean(axis=1)
    left, right = np.median(yaw[list(SAD_LOOKS_LEFT)]), np.median(yaw[list(SAD_LOOKS_RIGHT)])
    assert right - left > 25.0                   # degrees: the irises cross a good part of the eye
    assert left < -10.0 and right > 5.0


def test_blink_is_relative_to_the_users_neutral():
    from emotional_avatar.landmarks.eyes import CLOSED_OPENNESS, eye_state, make_eye_neutral

    smile = readings(SMILE)
    neutral = make_eye_neutral(smile[:5])
    still = np.array([eye_state(r, neutral).blink for r in smile[:15]])
    assert still.max() < 0.15
    shut = eye_state(smile[SMILE_BLINK], neutral)
    assert shut.blink.min() > 0.85
    assert not shut.gaze_valid.any() and shut.mean_gaze is None
    closed = smile[SMILE_BLINK].copy()
    closed[:, 0] = CLOSED_OPENNESS / 2
    np.testing.assert_array_equal(eye_state(closed, neutral).blink, [1.0, 1.0])
    np.testing.assert_allclose(eye_state(neutral.reading, neutral).gaze, 0.0)


def _shut(reading, neutral) -> np.ndarray:
    from emotional_avatar.landmarks.eyes import eye_state

    return np.array([eye_state(r, neutral).blink.min() > 0.5 for r in reading])


def _tracked(eyes, video: str) -> tuple[np.ndarray, np.ndarray]:
    out = [eyes.update(rgb, marks) for rgb, marks in zip(frames(video), landmarks(video))]
    return np.array([reading for reading, _ in out]), np.array([fresh for _, fresh in out])


def _shut_frames_missed(video: str, reading: np.ndarray) -> list[int]:
    """Frames both eyes are shut on (the network on every frame) that ``reading`` does not read shut, even 2
    frames later (bench/eye_tracking.py's measure)."""
    from emotional_avatar.landmarks.eyes import make_eye_neutral

    neutral = make_eye_neutral(readings(video)[:5])
    truth, shut = _shut(readings(video), neutral), _shut(reading, neutral)
    return [int(i) for i in np.flatnonzero(truth) if not shut[i:i + 3].any()]


def test_the_lid_profile_sees_a_blink_and_not_the_light():
    from emotional_avatar.landmarks.eyes import LID_CHANGE, lid_profiles
    from emotional_avatar.landmarks.iris import eye_crop_maps

    model = iris_model()
    crops = [model.crops(rgb, eye_crop_maps(marks)) for rgb, marks in zip(frames(SMILE), landmarks(SMILE))]
    profiles = np.array([lid_profiles(c) for c in crops])
    change = np.abs(profiles - profiles[0]).mean(axis=2).max(axis=1)
    assert change[1:16].max() < LID_CHANGE / 1.5          # the man sits still, eyes open
    assert change[SMILE_BLINK - 1] > 2 * LID_CHANGE        # and blinks
    # a dimmer, flatter light leaves the profile alone (standard scores)
    dimmed = (crops[5].astype(np.float32) * 0.6 + 30.0).astype(np.uint8)
    np.testing.assert_allclose(lid_profiles(dimmed), lid_profiles(crops[5]), atol=0.03)


@pytest.mark.parametrize("video", [SMILE, SAD])
def test_the_tracker_reads_every_shut_frame_on_a_fraction_of_frames(video):
    from emotional_avatar.landmarks.eyes import EyeTracker

    reading, ran = _tracked(EyeTracker(iris_model()), video)
    assert _shut_frames_missed(video, reading) == []
    assert ran.mean() < 0.3
    # what the trigger is for: the same refresh without it misses the smile video's blink and some of the
    # crying video's closings
    fixed, _ = _tracked(EyeTracker(iris_model(), every=10, change=None), video)
    assert len(_shut_frames_missed(video, fixed)) >= 2


def test_the_tracker_reuses_the_networks_reading_between_runs():
    from emotional_avatar.landmarks.eyes import EyeTracker

    reading, ran = _tracked(EyeTracker(iris_model()), SMILE)
    assert ran[0] and ran[SMILE_BLINK - 1] and not ran.all()
    last = np.maximum.accumulate(np.where(ran, np.arange(len(ran)), 0))      # the network's last run
    np.testing.assert_allclose(reading, readings(SMILE)[last], atol=1e-3)
    assert np.diff(np.flatnonzero(ran)).max() <= 10                         # at least every 10th frame
    every = EyeTracker(iris_model(), every=1)
    assert all(fresh for _, fresh in (every.update(rgb, m) for rgb, m in zip(frames(SMILE)[:8], landmarks(SMILE))))
    fixed = EyeTracker(iris_model(), every=3, change=None)
    assert [fresh for _, fresh in (fixed.update(rgb, m) for rgb, m in zip(frames(SMILE)[:7], landmarks(SMILE)))] \
        == [True, False, False, True, False, False, True]
    with pytest.raises(ValueError, match="every"):
        EyeTracker(iris_model(), every=0)


@functools.lru_cache(maxsize=None)
def smile_analyses():
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    analyzer = ExpressionAnalyzer(tracker=tracker(), visibility=False)
    tracker().reset()
    out = tuple(analyzer.analyze(rgb, i / 30.0, i) for i, rgb in enumerate(frames(SMILE)))
    tracker().reset()
    return out, analyzer.neutral.landmarks


def test_the_analyzer_fills_the_eyes():
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    analyses, _ = smile_analyses()
    assert all(a.eyes is not None for a in analyses)
    assert analyses[SMILE_BLINK].eyes.blink.min() > 0.8
    assert max(a.eyes.blink.max() for a in analyses[:15]) < 0.15
    off = ExpressionAnalyzer(tracker=tracker(), visibility=False, eyes=False)
    tracker().reset()
    assert off.analyze(frames(SMILE)[0]).eyes is None
    assert off.analyze(np.zeros((360, 640, 3), np.uint8)).eyes is None
    tracker().reset()


def _driver(settings=None):
    from emotional_avatar.animation.defaults import DEFAULT_SETS_PATH, load_default_sets
    from emotional_avatar.animation.displacements import read_document
    from emotional_avatar.animation.driver import AvatarDriver
    from emotional_avatar.avatar import load_default_avatar

    head = load_default_avatar().head
    handles = np.array(read_document(DEFAULT_SETS_PATH)["provenance"]["handle_vertices"])
    driver = AvatarDriver(head.vertices[handles], load_default_sets()[1], settings)
    driver.set_user_neutral(smile_analyses()[1])
    return driver


def test_the_driver_writes_the_blink_and_gaze_keys():
    from emotional_avatar.animation.driver import DriveSettings
    from emotional_avatar.animation.patterns import BLINK_KEYS, GAZE_KEYS

    analyses, _ = smile_analyses()
    driver = _driver()
    values = [driver.step(a).values for a in analyses]
    keys = [*BLINK_KEYS.values(), *GAZE_KEYS.values()]
    assert all(set(keys) <= set(v) for v in values)
    assert values[SMILE_BLINK]["EA blink L"] > 0.8 and values[SMILE_BLINK]["EA blink R"] > 0.8
    assert max(v["EA blink L"] for v in values[:15]) < 0.15
    for v in values:
        assert all(0.0 <= v[k] <= 1.0 for k in keys)
        assert min(v["EA gaze left"], v["EA gaze right"]) == 0.0
        assert min(v["EA gaze up"], v["EA gaze down"]) == 0.0
    off = _driver(DriveSettings(blink=False, gaze=False))
    assert all(off.step(a).values[k] == 0.0 for a in analyses for k in keys)


def test_the_driver_opens_the_eyes_without_a_face_and_follows_them_on_low_confidence():
    analyses, _ = smile_analyses()
    driver = _driver()
    for a in analyses[:SMILE_BLINK + 1]:
        shut = driver.step(a).values
    looking = dataclasses.replace(analyses[10], time=analyses[SMILE_BLINK].time + 0.1,
                                  eyes=dataclasses.replace(analyses[10].eyes, gaze=np.full((2, 2), 15.0)))
    seen = driver.step(looking).values
    assert seen["EA gaze left"] > 0.0 and seen["EA gaze up"] > 0.0
    # a hand over the mouth (the face's visibility low) does not hide the eyes: they still drive their keys
    hidden = dataclasses.replace(analyses[SMILE_BLINK], visibility=0.0)
    assert hidden.low_confidence
    followed = driver.step(hidden).values
    assert followed["EA blink L"] > 0.8 and seen["EA blink L"] < 0.5
    assert shut["EA blink L"] > 0.8
    driver.step(looking)
    gone = dataclasses.replace(analyses[SMILE_BLINK], face_found=False, landmarks=None, probabilities=None,
                               eyes=None)
    relaxed = [driver.step(gone).values for _ in range(20)]
    assert relaxed[0]["EA blink L"] == 0.0 and relaxed[0]["EA blink R"] == 0.0
    assert 0.0 < relaxed[0]["EA gaze left"] < seen["EA gaze left"]
    assert relaxed[-1]["EA gaze left"] < 0.01


def test_the_eyes_map_as_the_head_rotation_does():
    # the driver's eye convention (image +x -> the avatar's own left, image up -> up) is the similarity the
    # head rotation goes through: a half turn about x
    driver = _driver()
    np.testing.assert_allclose(driver._rotation_frame, np.diag([1.0, -1.0, -1.0]), atol=0.1)


def test_a_missing_iris_model_names_set_up(tmp_path, monkeypatch):
    from emotional_avatar.landmarks.iris import IrisModel

    monkeypatch.setenv("EMOTIONAL_AVATAR_DATA", str(tmp_path))
    with pytest.raises(MissingAssetError, match=r"iris_landmark\.tflite.*run set-up first"):
        IrisModel()
