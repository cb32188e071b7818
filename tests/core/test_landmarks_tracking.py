"""Tracking through the real videos: detect once, follow, re-detect after a loss."""

from __future__ import annotations

import numpy as np

from testdata import shared
from emotional_avatar.capture import VideoSource
from emotional_avatar.landmarks import indices as ix
from trackdata import SAD, SMILE, track, tracker


def test_detector_runs_once_then_landmarks_carry_the_track():
    results = track(SMILE)
    assert len(results) == 72 and all(r.face_found for r in results)
    assert results[0].detected and not any(r.detected for r in results[1:])
    marks = np.array([r.landmarks for r in results])
    # the man sits still: the nose moves a few pixels, not tens
    nose = marks[:, ix.NOSE_TIP, :2]
    assert np.abs(nose - nose.mean(axis=0)).max() < 25


def test_hand_over_face_keeps_or_recovers_the_face():
    results = track(SAD)
    found = np.array([r.face_found for r in results])
    assert found.mean() > 0.95                    # the hand covers part of the face, rarely all of it
    assert found[-50:].all()


def test_lost_face_is_reported_and_redetected():
    t = tracker()
    t.reset()
    frames = [f.rgb for _, f in zip(range(5), VideoSource(shared("video", SMILE)))]
    first = t.update(frames[0])
    blank = t.update(np.zeros_like(frames[1]))
    again = t.update(frames[2])
    assert first.face_found and first.detected
    assert not blank.face_found and blank.landmarks is None
    assert again.face_found and again.detected
    assert np.linalg.norm(again.landmarks[ix.NOSE_TIP] - first.landmarks[ix.NOSE_TIP]) < 20
    t.reset()


def test_with_several_faces_the_followed_face_stays_followed():
    from emotional_avatar.capture.images import read_rgb

    t = tracker()
    group = read_rgb(shared("faces", "unlabelled", "multi_face.jpg"))
    faces = sorted(t.detector.detect(group), key=lambda d: d.area)
    smaller, larger = faces[0], faces[-1]
    # first frame: only the smaller face is visible (the rest of the picture blacked out)
    only_small = np.zeros_like(group)
    x0, y0, x1, y1 = (smaller.box + np.array([-40, -40, 40, 40])).astype(int).clip(0)
    only_small[y0:y1, x0:x1] = group[y0:y1, x0:x1]
    t.reset()
    first = t.update(only_small)
    lost = t.update(np.zeros_like(group))
    again = t.update(group)                      # both faces now; the larger would win at a fresh start
    assert first.face_found and not lost.face_found and again.face_found and again.detected
    nose = again.landmarks[ix.NOSE_TIP, :2]
    assert np.linalg.norm(nose - smaller.center) < np.linalg.norm(nose - larger.center)
    t.reset()
    assert np.linalg.norm(t.update(group).landmarks[ix.NOSE_TIP, :2] - larger.center) < 0.5 * (
        larger.box[2] - larger.box[0])
    t.reset()


def _still_jitter(t) -> float:
    """Mean second difference (pixels) of the points over the still neutral start of the smile video."""
    t.reset()
    marks = np.array([t.update(frame.rgb).landmarks for frame, _ in zip(VideoSource(shared("video", SMILE)), range(17))])
    t.reset()
    return float(np.linalg.norm(np.diff(marks[..., :2], n=2, axis=0), axis=-1).mean())


def test_two_shifted_crops_shake_less_than_one():
    from emotional_avatar.landmarks import FaceTracker

    default = tracker()
    assert len(default.crop_shifts) == 2
    single = FaceTracker(default.detector, default.mesh, crop_shifts=(0.0,))
    assert _still_jitter(default) < 0.85 * _still_jitter(single)


def test_shifted_crop_moves_towards_the_forehead():
    from emotional_avatar.landmarks.roi import Roi

    upright = Roi(np.array([100.0, 100.0]), 50.0, 0.0).shifted(0.1)
    assert np.allclose(upright.center, [100.0, 95.0])          # image y points down
    turned = Roi(np.array([100.0, 100.0]), 50.0, np.pi / 2).shifted(0.1)
    assert np.allclose(turned.center, [105.0, 100.0])          # face rolled 90 degrees: its up is +x


def test_shifted_crops_from_one_warp_are_the_crops_warped_one_by_one():
    """The default two crops are rows of one taller warp: the same pixels as two warps (a rolled face)."""
    from emotional_avatar.landmarks.roi import Roi
    from emotional_avatar.landmarks.tracker import CROP_SHIFTS

    frame = next(iter(VideoSource(shared("video", SAD)))).rgb
    roi = Roi(np.array([330.0, 170.0]), 190.0, 0.3)
    mesh = tracker().mesh
    for shifts in (CROP_SHIFTS, (0.05, 0.0, -0.05), (0.03, -0.03)):       # the last: 11.52 px apart, one by one
        crops = mesh.shifted_crops(frame, roi, shifts)
        for s, crop in zip(shifts, crops):
            alone = mesh.crop(frame, roi.shifted(s)).astype(int)
            assert crop.shape == (192, 192, 3) and np.abs(crop.astype(int) - alone).max() <= 1, s


def test_crop_points_map_back_to_the_image_points():
    """``crop_to_image`` undoes ``image_to_crop`` on a rolled, real-sized crop (its inverse is closed-form)."""
    from emotional_avatar.landmarks.roi import Roi

    roi = Roi(np.array([321.5, 207.25]), 173.0, 0.4)
    image = np.random.default_rng(0).uniform(150, 450, (50, 3))
    m = roi.image_to_crop(192)
    crop = np.hstack([image[:, :2] @ m[:, :2].T + m[:, 2], image[:, 2:] * 192 / 173.0])
    assert np.allclose(roi.crop_to_image(crop, 192), image, atol=1e-9)
