"""Face-visibility confidence on the real videos: a hand over the face is flagged, a free face is not."""

from __future__ import annotations

import csv
import functools
import subprocess
import sys
import time

import numpy as np
import pytest

from testdata import shared
from trackdata import SAD, SEGMENTS, SMILE, track, tracker


def _occluded(video: str) -> tuple[np.ndarray, np.ndarray]:
    """(occluded, transition) per frame from the committed segment labels."""
    rows = [r for r in csv.DictReader(line for line in SEGMENTS.open() if not line.startswith("#"))
            if r["video"] == video]
    n = int(rows[-1]["last"]) + 1
    occluded, transition = np.zeros(n, bool), np.zeros(n, bool)
    for r in rows:
        occluded[int(r["first"]):int(r["last"]) + 1] = r["occluded"] == "1"
        transition[int(r["first"]):int(r["last"]) + 1] = r["label"] == "transition"
    return occluded, transition


@functools.lru_cache(maxsize=None)
def confidences(video: str) -> np.ndarray:
    """Visibility confidence of every frame of a shared video (tracked once per session)."""
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.landmarks.visibility import VisibilityEstimator

    estimator = VisibilityEstimator()
    results = track(video)
    frames = VideoSource(shared("video", video))
    conf = [estimator.update(f.rgb, r.landmarks if r.face_found else None) for f, r in zip(frames, results)]
    assert len(conf) == len(results)
    return np.array(conf)


def test_hand_over_the_face_is_flagged_and_the_free_face_is_not():
    from emotional_avatar.landmarks.visibility import LOW_VISIBILITY

    conf = confidences(SAD)
    occluded, transition = _occluded(SAD)
    flagged = conf < LOW_VISIBILITY
    free = ~occluded & ~transition
    assert occluded.sum() == 164 and free.sum() == 288
    assert flagged[occluded].mean() >= 0.85               # measured 0.95
    assert flagged[64:144].mean() >= 0.8                  # fingers across the lips / over nose and mouth: 0.90
    assert flagged[144:228].mean() >= 0.9                 # hand over the mouth, looking up: 1.00
    assert flagged[free].mean() <= 0.03                   # crying and laughing, head turning: 0.00
    # ranking, whatever the threshold: nearly every free frame above nearly every occluded one
    a, b = conf[free], conf[occluded]
    auc = np.mean(a[:, None] > b[None, :]) + 0.5 * np.mean(a[:, None] == b[None, :])
    assert auc >= 0.97                                    # measured 0.999


def test_no_false_alarm_without_occlusion():
    from emotional_avatar.landmarks.visibility import LOW_VISIBILITY

    conf = confidences(SMILE)
    assert len(conf) == 72
    assert np.mean(conf < LOW_VISIBILITY) <= 0.03         # measured 0.00 (neutral and broad smile)
    assert np.median(conf) > 0.9


def test_template_is_symmetric_and_pairs_points_like_facemesh():
    """The mirror pairing must be FaceMesh's own: the network run on a flipped crop, flipped back and
    re-indexed by the pairing, lands on the plain run's points (a wrong pair would be off by the mouth's
    or an eye's width)."""
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.landmarks.facemesh import CROP_SIZE
    from emotional_avatar.landmarks.roi import roi_from_landmarks
    from emotional_avatar.landmarks.visibility import load_template

    points, mirror = load_template()
    assert np.allclose(points[mirror] * [-1, 1], points, atol=1e-3)
    midline = mirror == np.arange(len(mirror))
    assert midline.sum() == 28 and np.allclose(points[midline, 0], 0, atol=1e-3)

    mesh = tracker().mesh
    results = track(SMILE)
    errors = []
    for i, frame in enumerate(VideoSource(shared("video", SMILE))):
        if i % 9:
            continue
        crop = mesh.crop(frame.rgb, roi_from_landmarks(results[i].landmarks))
        plain = _run_crop(mesh, crop)
        flipped = _run_crop(mesh, np.ascontiguousarray(crop[:, ::-1]))
        flipped[:, 0] = CROP_SIZE - flipped[:, 0]
        errors.append((np.linalg.norm(flipped[:, :2] - plain[mirror, :2], axis=1),
                       np.linalg.norm(flipped[:, :2] - plain[:, :2], axis=1)))
    paired, unpaired = (np.median([e[k] for e in errors], axis=0) for k in (0, 1))
    assert np.median(paired) < 2.5 and paired.max() < 6.0          # crop pixels (192 wide); measured 1.6 / 3.5
    assert np.median(unpaired[~midline]) > 4 * np.median(paired)   # identity pairing: far off


def _run_crop(mesh, crop: np.ndarray) -> np.ndarray:
    from emotional_avatar.landmarks.facemesh import N_LANDMARKS
    from emotional_avatar.landmarks.tflite import outputs_by_size

    blob = crop.astype(np.float32).transpose(2, 0, 1)[None] / 255.0
    out = outputs_by_size(mesh.net, blob, {"landmarks": N_LANDMARKS * 3, "presence": 1})
    return out["landmarks"].reshape(N_LANDMARKS, 3).astype(np.float64)


def test_no_face_blank_frames_and_faces_leaving_the_image_are_honest():
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.errors import InvalidInputError
    from emotional_avatar.landmarks.visibility import LOW_VISIBILITY, VisibilityEstimator

    frame = next(iter(VideoSource(shared("video", SMILE)))).rgb
    landmarks = track(SMILE)[0].landmarks
    est = VisibilityEstimator()
    assert est.update(frame, None) == 0.0 and np.isnan(est.last.score)
    assert est.update(frame, np.full((468, 3), np.nan)) == 0.0
    with pytest.raises(InvalidInputError):
        est.update(frame, np.zeros((10, 2)))
    seen = est.update(frame, landmarks)
    assert seen > 0.9 and est.last.visible and set(est.last.regions) >= {"mouth", "chin", "eyes"}
    est.reset()
    assert est.update(np.zeros_like(frame), landmarks) < LOW_VISIBILITY       # nothing to see there
    est.reset()
    grey = frame.mean(axis=2).astype(np.uint8)
    assert abs(est.update(grey, landmarks) - seen) < 0.1                      # a grey frame works alike
    est.reset()
    shifted = landmarks.copy()
    shifted[:, 1] += frame.shape[0] - landmarks[:, 1].mean()                  # the lower face below the image
    assert est.update(frame, shifted) < LOW_VISIBILITY


def test_cost_per_frame_is_small():
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.landmarks.visibility import VisibilityEstimator

    results = track(SMILE)
    frames = [f.rgb for _, f in zip(range(30), VideoSource(shared("video", SMILE)))]
    est = VisibilityEstimator()
    times = []
    for _ in range(3):
        for frame, r in zip(frames, results):
            t0 = time.perf_counter()
            est.update(frame, r.landmarks)
            times.append(time.perf_counter() - t0)
    assert np.median(times) < 1.5e-3                      # target 1.5 ms at 640x360, one core; measured ~0.4


def test_visibility_imports_without_bpy():
    code = "import sys, emotional_avatar.landmarks.visibility; assert 'bpy' not in sys.modules, 'bpy imported'"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
