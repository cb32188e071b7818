"""Helpers shared by the bench scripts: paths, segment labels, tracking a shared video, printing a confusion matrix.

Run the scripts from the project root, e.g. ``python bench/speed.py``; set EMOTIONAL_AVATAR_DATA to the models
and EMOTIONAL_AVATAR_SHARED to ../shared if it is elsewhere.
"""

from __future__ import annotations

import csv
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
SHARED = Path(os.environ.get("EMOTIONAL_AVATAR_SHARED", ROOT.parent / "shared")) / "data"
SEGMENTS = ROOT / "bench" / "labels" / "video_segments.csv"
VIDEOS = ("smile_neutral_640x360.mp4", "sad_to_happy_640x360.mp4")


def one_thread() -> None:
    import cv2

    cv2.setNumThreads(1)


def segment_labels(video: str) -> np.ndarray:
    """Per-frame labels from the committed segment CSV (strings; 'transition' between expressions)."""
    rows = [r for r in csv.DictReader(line for line in SEGMENTS.open() if not line.startswith("#"))
            if r["video"] == video]
    labels = np.empty(int(rows[-1]["last"]) + 1, dtype=object)
    occluded = np.zeros(len(labels), bool)
    for r in rows:
        labels[int(r["first"]):int(r["last"]) + 1] = r["label"]
        occluded[int(r["first"]):int(r["last"]) + 1] = r["occluded"] == "1"
    return labels.astype(str), occluded


def track_video(video: str, tracker=None, appearance=None, visibility=None):
    """(landmarks (n, 468, 3) NaN where no face, face_found (n,), network (n, 7) or None, visibility (n,) or None).

    The network's probabilities need an ``AppearanceModel``, the visibility a ``VisibilityEstimator``.
    """
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.landmarks import FaceTracker

    tracker = tracker or FaceTracker()
    tracker.reset()
    marks, found, net, seen = [], [], [], []
    for frame in VideoSource(SHARED / "video" / video):
        result = tracker.update(frame.rgb)
        found.append(result.face_found)
        marks.append(result.landmarks if result.face_found else np.full((468, 3), np.nan))
        if visibility is not None:
            seen.append(visibility.update(frame.rgb, result.landmarks))
        if appearance is not None:
            net.append(appearance.read(frame.rgb, result.landmarks).net_probabilities if result.face_found
                       else np.full(7, np.nan))
    return (np.array(marks), np.array(found), np.array(net) if appearance is not None else None,
            np.array(seen) if visibility is not None else None)


def report(title: str, truth, predicted, classes) -> float:
    """Print per-class recall and the confusion matrix (rows true, columns predicted); return balanced accuracy.

    An item predicted as none of ``classes`` (no face found) counts as wrong: it is in its class's row, in the
    "no answer" column, and in the recall's denominator, as a user sees it (no label is no right label)."""
    truth, predicted = np.asarray(truth), np.asarray(predicted)
    present = [c for c in classes if np.any(truth == c)]
    print(f"\n{title}  (n={len(truth)})")
    print(" " * 12 + "".join(f"{c[:9]:>10}" for c in classes) + " no answer    recall")
    recalls = []
    for c in present:
        row = [int(np.sum((truth == c) & (predicted == p))) for p in classes]
        unanswered = int(np.sum(truth == c)) - sum(row)
        recall = row[classes.index(c)] / int(np.sum(truth == c))
        recalls.append(recall)
        print(f"{c:<12}" + "".join(f"{v:>10d}" for v in row) + f"{unanswered:>10d}    {recall:.3f}")
    balanced = float(np.mean(recalls))
    print(f"accuracy {np.mean(truth == predicted):.3f}   balanced accuracy {balanced:.3f}")
    return balanced
