"""Per-frame cost at 640x480 on one core: detector only, FaceMesh only, and the whole analysis while tracking.

Frames are the real smile video padded from 640x360 to 640x480 (so faces keep their shape); each stage runs
over every frame several times; median and p95 of the per-frame wall time are printed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import figures
from common import SHARED, VIDEOS, one_thread

REPEATS = 4                                  # passes over the 72 frames per line (``--repeats``)
FRAME = "per frame, 640x480 (the smile video padded), cv2 on 1 thread"


def frames_640x480() -> list[np.ndarray]:
    import cv2

    from emotional_avatar.capture import VideoSource

    video = VideoSource(SHARED / "video" / VIDEOS[0])
    return [cv2.copyMakeBorder(f.rgb, 60, 60, 0, 0, cv2.BORDER_CONSTANT) for f in video]


def timed(fn, frames, repeats=None) -> np.ndarray:
    """Per-frame wall time in ms of ``fn`` over ``frames``, ``repeats`` passes (default REPEATS)."""
    repeats = repeats or REPEATS
    times = []
    for _ in range(repeats):
        for frame in frames:
            start = time.perf_counter()
            fn(frame)
            times.append(time.perf_counter() - start)
    return np.array(times) * 1000


def timed_pairs(fn, frames, repeats=None) -> np.ndarray:
    """Per-frame wall time in ms over pairs of consecutive frames (each sample: the pair's time / 2), for a
    path that does its heavy part on every other frame (``network_every=2``): a per-frame median would land
    on one of the two kinds of frame, a pair's mean is what a sequence costs a frame."""
    ms = timed(fn, frames, repeats)
    return ms[: len(ms) // 2 * 2].reshape(-1, 2).mean(axis=1)


def show(name, ms, key=None, what=None):
    """Print a line; with ``key``, hand the samples to run_all (bench/figures.py)."""
    if key:
        figures.samples(key, ms, "ms", f"{what or name}; {FRAME}")
    med, p95 = np.median(ms), np.percentile(ms, 95)
    print(f"{name:<44} median {med:6.2f} ms  p95 {p95:6.2f} ms  ({1000 / med:6.0f} fps at the median)")


def main():
    global REPEATS
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=REPEATS, help="passes over the frames per line")
    REPEATS = parser.parse_args().repeats
    one_thread()
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar.landmarks.tracker import ONE_CROP
    from emotional_avatar.landmarks.roi import roi_from_landmarks
    from emotional_avatar.landmarks.smoothing import OneEuroFilter

    frames = frames_640x480()
    print(f"{len(frames)} frames of {frames[0].shape[1]}x{frames[0].shape[0]}, cv2.setNumThreads(1)")
    tracker = FaceTracker()
    show("detector only (BlazeFace + decode)", timed(tracker.detector.detect, frames), "detector_ms",
         "BlazeFace alone: resize, forward pass, decode, NMS")
    roi = roi_from_landmarks(tracker.process_image(frames[0]).landmarks)
    show("landmarks only (crop + FaceMesh)", timed(lambda f: tracker.mesh.run(f, roi), frames), "facemesh_ms",
         "one FaceMesh pass: rotated crop + forward pass + output handling")
    show("re-detection frame (detector + FaceMesh, refined twice on 2 crops)", timed(tracker.process_image, frames, repeats=2))
    from emotional_avatar.appearance import AppearanceModel, face_crop
    from emotional_avatar.expression.prototypes import PrototypeClassifier

    model = AppearanceModel()
    landmarks = tracker.process_image(frames[0]).landmarks
    show("expression network only (crop + network)", timed(lambda f: model.read(f, landmarks), frames), "network_ms",
         "face-api.js expression network: upright 112x112 crop + forward pass")
    show("  of which the crop", timed(lambda f: face_crop(f, landmarks), frames))
    analyzer = ExpressionAnalyzer(tracker=tracker)
    analyzer.analyze(frames[0])
    show("uncalibrated (default): tracking + features + network + filter", timed(analyzer.analyze, frames),
         "uncalibrated_ms", "uncalibrated analysis while tracking: two FaceMesh crops, features, visibility, "
         "expression network, filter")
    one = ExpressionAnalyzer(tracker=FaceTracker(crop_shifts=ONE_CROP))
    one.analyze(frames[0])
    show("uncalibrated, one crop (--one-crop)", timed(one.analyze, frames), "uncalibrated_one_crop_ms",
         "as uncalibrated_ms with one FaceMesh crop a frame (Precise Landmarks off, --one-crop)")
    fast = ExpressionAnalyzer(tracker=FaceTracker(crop_shifts=ONE_CROP), network_every=2)
    fast.analyze(frames[0])
    show("uncalibrated, one crop, network every 2nd frame", timed_pairs(fast.analyze, frames), "uncalibrated_fast_ms",
         "as uncalibrated_one_crop_ms, the network on every other frame (--one-crop --network-every 2; Precise "
         "Landmarks off, Fast Expression Network on); per frame as the mean of each pair of frames")
    rules = ExpressionAnalyzer(tracker=FaceTracker(), classifier=PrototypeClassifier())
    show("tracking + features + rules + filter (no network)", timed(rules.analyze, frames))
    smooth = ExpressionAnalyzer(tracker=FaceTracker(), smoothing=OneEuroFilter())
    clock = iter(np.arange(10000) / 30.0)
    show("  ... with One Euro smoothing", timed(lambda f: smooth.analyze(f, next(clock)), frames))
    # per-user SVC path: calibrate on this video's own frames (neutral 0-16, happy 20-67)
    from emotional_avatar.expression.calibration import UserClassifier
    from emotional_avatar.expression.features import make_neutral, measure_frames

    marks = np.array([tracker.process_image(f).landmarks for f in frames])
    net = np.array([model.read(f, m).net_probabilities for f, m in zip(frames, marks)])
    neutral = make_neutral(marks[:8])
    X, head_pose = measure_frames(marks, neutral)
    y = np.array(["neutral"] * 17 + ["transition"] * 3 + ["happy"] * 48 + ["transition"] * 4)
    keep = y != "transition"
    geometric = ExpressionAnalyzer(tracker=FaceTracker(), classifier=UserClassifier(
        neutral, X[keep], y[keep], head_pose=head_pose[keep]))
    show("calibrated --geometry-only: tracking + features + pose-compensated SVC + filter",
         timed(geometric.analyze, frames), "calibrated_ms", "calibrated analysis while tracking, the geometry alone "
         "(--geometry-only): two FaceMesh crops, features, visibility, pose-compensated per-user SVC, filter")
    one_cal = ExpressionAnalyzer(tracker=FaceTracker(crop_shifts=ONE_CROP), classifier=geometric.classifier)
    show("calibrated, one crop", timed(one_cal.analyze, frames), "calibrated_one_crop_ms",
         "as calibrated_ms with one FaceMesh crop a frame (timing only: the calibration is the two-crop one)")
    user = ExpressionAnalyzer(tracker=FaceTracker(), classifier=UserClassifier(
        neutral, X[keep], y[keep], appearance=net[keep], head_pose=head_pose[keep]))
    show("calibrated (default): ... + network + SVC + filter", timed(user.analyze, frames),
         "calibrated_with_network_ms", "as calibrated_ms, the SVC also reading the network (the default since "
         "2026-12-21)")
    user_fast = ExpressionAnalyzer(tracker=FaceTracker(), classifier=user.classifier, network_every=2)
    show("calibrated (default), network every 2nd frame", timed_pairs(user_fast.analyze, frames),
         "calibrated_fast_network_ms", "as calibrated_with_network_ms, the network on every other frame (Fast "
         "Expression Network on); per frame as the mean of each pair of frames")


if __name__ == "__main__":
    main()
