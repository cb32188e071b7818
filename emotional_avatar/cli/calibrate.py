"""``calibrate``: train the per-user expression classifier from recordings of each expression."""

from __future__ import annotations

import numpy as np

HELP = "train the per-user expression classifier from a video, image or folder per expression"


def add_arguments(parser):
    from ..expression import CLASSES

    for label in CLASSES:
        parser.add_argument(f"--{label}", required=True, metavar="PATH",
                            help=f"video, image or folder of images of the user looking {label}")
    parser.add_argument("--out", required=True, help="calibration JSON to write")
    parser.add_argument("--max-frames", type=int, default=300, help="frames used per expression (default 300)")
    parser.add_argument("--folds", type=int, default=5, help="cross-validation folds (default 5)")


def run(args) -> int:
    import cv2

    from ..expression import CLASSES
    from ..expression.calibration import UserClassifier, cross_validate
    from ..expression.collect import collect_landmarks
    from ..expression.features import features, make_neutral
    from ..expression.persist import save
    from ..landmarks.tracker import FaceTracker

    cv2.setNumThreads(1)
    tracker = FaceTracker()
    per_class = {label: collect_landmarks(getattr(args, label), tracker, args.max_frames) for label in CLASSES}
    for label, marks in per_class.items():
        print(f"{label:<10} {len(marks)} frames with a face")
    neutral = make_neutral(per_class["neutral"])
    X = np.array([features(m, neutral)[0] for label in CLASSES for m in per_class[label]])
    y = np.array([label for label in CLASSES for _ in per_class[label]])
    report = cross_validate(X, y, args.folds)
    print(report.text())
    save(UserClassifier(neutral, X, y), args.out, report)
    print(f"wrote {args.out}")
    return 0
