"""``calibrate``: train the per-user expression classifier from recordings of each expression."""

from __future__ import annotations

from pathlib import Path

HELP = "train the per-user expression classifier from a video, image or folder per expression"


def add_arguments(parser):
    from ..expression import CLASSES

    for label in CLASSES:
        parser.add_argument(f"--{label}", required=True, metavar="PATH",
                            help=f"video, image or folder of images of the user looking {label}")
    parser.add_argument("--out", required=True, help="calibration JSON to write")
    parser.add_argument("--max-frames", type=int, default=300, help="frames used per expression (default 300)")
    parser.add_argument("--folds", type=int, default=5, help="cross-validation folds (default 5)")
    parser.add_argument("--one-crop", action="store_true",
                        help="track with one FaceMesh pass a frame (~3 ms faster); the calibration keeps it")
    parser.add_argument("--with-network", action="store_true",
                        help="also train on the expression network's probabilities (measured no better once the "
                        "head pose is compensated, and ~2.7 ms a frame slower; bench/NOTES.md)")
    parser.add_argument("--geometry-only", action="store_true",
                        help="the landmark geometry alone: the default now, kept for older scripts")


def check(args) -> None:
    """Options, the five recordings (five different ones) and ``--out``, before any work."""
    from ..errors import InvalidInputError
    from ..expression import CLASSES
    from ..files import check_output, same_file
    from .options import integer

    integer(args.max_frames, "--max-frames", 1, 100_000)
    integer(args.folds, "--folds", 2, 100)
    paths = {label: getattr(args, label) for label in CLASSES}
    files = [(label, path) for label, path in paths.items() if Path(path).exists()]   # not camera indices
    for i, (label, path) in enumerate(files):
        for other, seen in files[:i]:
            if same_file(path, seen):
                raise InvalidInputError(f"--{label} and --{other} are the same recording ({path}): "
                                        "give each expression its own video, image or folder")
    check_output(args.out, inputs=paths.values())


def run(args) -> int:
    import cv2

    from ..appearance import AppearanceModel
    from ..expression import CLASSES
    from ..expression.calibration import calibrate
    from ..expression.collect import collect_faces
    from ..expression.persist import save
    from ..landmarks.tracker import ONE_CROP, FaceTracker

    check(args)
    cv2.setNumThreads(1)
    tracker = FaceTracker(crop_shifts=ONE_CROP) if args.one_crop else FaceTracker()
    appearance = AppearanceModel() if args.with_network and not args.geometry_only else None
    per_class = {label: collect_faces(getattr(args, label), tracker, args.max_frames, appearance)
                 for label in CLASSES}
    for label, faces in per_class.items():
        print(f"{label:<10} {len(faces)} frames with a face")
    classifier, report = calibrate({label: faces.landmarks for label, faces in per_class.items()},
                                   None if appearance is None else
                                   {label: faces.appearance for label, faces in per_class.items()}, args.folds,
                                   tracker.crop_shifts)
    print(report.text())
    save(classifier, args.out, report, inputs=[getattr(args, label) for label in CLASSES])
    print(f"wrote {args.out}")
    return 0
