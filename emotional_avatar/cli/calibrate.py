"""``calibrate``: train the per-user expression classifier from recordings of each expression."""

from __future__ import annotations

from pathlib import Path

HELP = "train the per-user expression classifier from takes (videos, images or folders) of each expression"


def add_arguments(parser):
    from ..expression import CLASSES

    for label in CLASSES:
        parser.add_argument(f"--{label}", required=True, metavar="PATH", nargs="+",
                            help=f"takes of the user looking {label}: one or more videos, images or folders of "
                            f"images, each one take (two or more: the report is a test on takes not trained on)")
    parser.add_argument("--out", required=True, help="calibration JSON to write")
    parser.add_argument("--max-frames", type=int, default=300, help="frames used per expression (default 300)")
    parser.add_argument("--folds", type=int, default=3,
                        help="an expression given in one take is validated across this many consecutive parts "
                        "of it (default 3)")
    parser.add_argument("--one-crop", action="store_true",
                        help="track with one FaceMesh pass a frame (~3 ms faster); the calibration keeps it")
    parser.add_argument("--geometry-only", action="store_true",
                        help="train on the landmark geometry alone, without the expression network's probabilities "
                        "(~4 ms a frame faster, but expressions stronger than the takes are misread; bench/NOTES.md)")
    parser.add_argument("--with-network", action="store_true",
                        help="also train on the expression network's probabilities: the default now, kept for "
                        "older scripts")


def check(args) -> None:
    """Options, the five recordings (five different ones) and ``--out``, before any work."""
    from ..errors import InvalidInputError
    from ..expression import CLASSES
    from ..files import check_output, same_file
    from .options import integer

    integer(args.max_frames, "--max-frames", 1, 100_000)
    integer(args.folds, "--folds", 2, 20)
    paths = [(label, path) for label in CLASSES for path in _takes(getattr(args, label))]
    files = [(label, path) for label, path in paths if Path(path).exists()]   # not camera indices
    for i, (label, path) in enumerate(files):
        for other, seen in files[:i]:
            if same_file(path, seen):
                raise InvalidInputError(f"--{label} and --{other} are the same recording ({path}): "
                                        "give each take of each expression its own video, image or folder")
    check_output(args.out, inputs=[path for _, path in paths])


def _takes(value) -> list:
    """One option's takes as a list (argparse gives a list; scripts may pass one path)."""
    return list(value) if isinstance(value, (list, tuple)) else [value]


def run(args) -> int:
    import cv2

    from ..appearance import AppearanceModel
    from ..expression import CLASSES
    import numpy as np

    from ..expression.calibration import CalibrationRefused, calibrate
    from ..expression.collect import collect_faces
    from ..expression.persist import save
    from ..landmarks.tracker import ONE_CROP, FaceTracker

    check(args)
    cv2.setNumThreads(1)
    tracker = FaceTracker(crop_shifts=ONE_CROP) if args.one_crop else FaceTracker()
    appearance = None if args.geometry_only else AppearanceModel()
    landmarks, readings, takes = {}, {}, {}
    for label in CLASSES:
        paths = _takes(getattr(args, label))
        limit = max(1, args.max_frames // len(paths))       # --max-frames is per expression, over its takes
        faces = [collect_faces(path, tracker, limit, appearance) for path in paths]
        landmarks[label] = np.concatenate([f.landmarks for f in faces])
        takes[label] = np.concatenate([np.full(len(f), k) for k, f in enumerate(faces)])
        if appearance is not None:
            readings[label] = np.concatenate([f.appearance for f in faces])
        print(f"{label:<10} {len(landmarks[label])} frames with a face in {len(paths)} take(s)")
    try:
        classifier, report = calibrate(landmarks, readings if appearance is not None else None, args.folds,
                                       tracker.crop_shifts, takes=takes)
    except CalibrationRefused as refused:
        print(refused.report.text())
        raise
    print(report.text())
    save(classifier, args.out, report, inputs=[p for label in CLASSES for p in _takes(getattr(args, label))])
    print(f"wrote {args.out}")
    return 0
