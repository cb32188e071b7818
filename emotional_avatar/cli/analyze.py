"""``analyze``: landmarks, features and expression of every frame of a video, as JSON."""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InvalidInputError, OutputError
from ..files import atomic_write, check_outputs, write_bytes
from .options import integer, number

#: seconds to wait for a camera frame: some cameras (and macOS's permission prompt) take a while to start
CAMERA_TIMEOUT = 10.0

HELP = "track the face in a video and write per-frame landmarks, AU features, probabilities and labels"


def add_arguments(parser):
    parser.add_argument("--video", required=True, nargs="+", metavar="INPUT",
                        help="video file, camera index (0, 1, ...), or photos: an image, a folder of images or "
                        "several of either. Photos are analyzed one by one (a fresh detection each, no "
                        "tracking, smoothing or temporal filter); videos and cameras are tracked and filtered")
    parser.add_argument("--max-frames", type=int, default=0,
                        help="stop after this many frames (0 = all; a camera runs until Ctrl-C without it)")
    parser.add_argument("--calibration", help="per-user calibration JSON (from 'calibrate'); without it the "
                        "person-independent expression network runs")
    parser.add_argument("--rules", action="store_true",
                        help="without calibration: the FACS rules on the geometry (first face = neutral) "
                        "instead of the expression network")
    parser.add_argument("--out", required=True, help="result JSON to write")
    parser.add_argument("--contact-sheet", help="PNG with a grid of annotated frames")
    parser.add_argument("--sheet-frames", type=int, default=24, help="frames on the contact sheet (default 24)")
    parser.add_argument("--neutral-frames", type=int, default=1,
                        help="without calibration: faces averaged as the neutral (default 1)")
    parser.add_argument("--one-crop", action="store_true",
                        help="one FaceMesh pass a frame instead of two (~3 ms faster, a little shakier); a "
                        "calibration is always tracked as it was recorded")
    parser.add_argument("--network-every", type=int, default=1, metavar="N",
                        help="videos and cameras: run the expression network on one frame in N and reuse its "
                        "reading between (default 1: every frame; 2 saves ~2 ms a frame; photos always run it)")
    parser.add_argument("--adapt-neutral", action="store_true",
                        help="videos and cameras: re-estimate the neutral slowly from frames recognised as neutral "
                        "(a calibration from another session, light or day)")
    parser.add_argument("--smooth", action="store_true", help="One Euro smoothing of the landmarks")
    parser.add_argument("--min-cutoff", type=float, default=1.0, help="One Euro min cut-off, Hz (default 1.0)")
    parser.add_argument("--beta", type=float, default=0.05, help="One Euro speed coefficient (default 0.05)")


def _frame_json(result) -> dict:
    from ..expression import CLASSES
    from ..expression.features import as_dict

    doc = {"time": round(result.time, 4), "index": result.index, "face_found": result.face_found,
           "label": result.label, "raw_label": result.raw_label, "low_confidence": result.low_confidence,
           "filtered": dict(zip(CLASSES, result.filtered.round(5).tolist()))}
    if result.landmarks is not None:
        doc["landmarks"] = result.landmarks.round(3).tolist()
    if result.features is not None:
        doc["features"] = as_dict(result.features)
        doc["probabilities"] = dict(zip(CLASSES, result.probabilities.round(5).tolist()))
        doc["head_quaternion"] = result.head_quaternion.round(6).tolist()
        doc["head_euler_degrees"] = result.head_euler.round(3).tolist()
    if result.visibility is not None:
        doc["visibility"] = round(float(result.visibility), 4)
    if result.appearance is not None:
        from ..appearance import NET_LABELS

        doc["network"] = dict(zip(NET_LABELS, result.appearance.astype(float).round(5).tolist()))
    return doc


def _inputs(video) -> list:
    """``--video`` as a list (argparse gives a list; scripts may pass one string)."""
    return list(video) if isinstance(video, (list, tuple)) else [video]


def source_mode(source) -> str:
    """How a source is analyzed: 'stills' (photos, each on its own), 'camera' or 'video' (tracked, filtered)."""
    from ..capture import CameraSource

    if getattr(source, "stills", False):
        return "stills"
    return "camera" if isinstance(source, CameraSource) else "video"


def check(args) -> None:
    """Every option and output path, before any work (``InvalidInputError``/``OutputError``, one line)."""
    import cv2

    integer(args.max_frames, "--max-frames", 0)
    integer(args.sheet_frames, "--sheet-frames", 1, 10_000)
    integer(args.neutral_frames, "--neutral-frames", 1, 10_000)
    integer(getattr(args, "network_every", 1), "--network-every", 1, 1000)
    number(args.min_cutoff, "--min-cutoff", 0.0, low_open=True)
    number(args.beta, "--beta", 0.0)
    check_outputs({"--out": args.out, "--contact-sheet": args.contact_sheet},
                  inputs=(*_inputs(args.video), args.calibration))
    if args.contact_sheet and not cv2.haveImageWriter(str(args.contact_sheet)):
        raise OutputError(f"--contact-sheet {args.contact_sheet}: not an image type OpenCV writes (use .png or .jpg)")


def run(args) -> int:
    import cv2

    from .console import Console

    from ..animation.pipeline import run_frames
    from ..capture import CameraSource, LatestFrameCapture, open_source
    from ..expression import CLASSES
    from ..expression.analyzer import ExpressionAnalyzer
    from ..expression.features import FEATURE_NAMES
    from ..expression.persist import load
    from ..expression.sheet import contact_sheet, draw
    from ..landmarks.smoothing import OneEuroFilter
    from ..landmarks.tracker import ONE_CROP

    check(args)
    cv2.setNumThreads(1)
    from ..expression.prototypes import PrototypeClassifier

    classifier = load(args.calibration) if args.calibration else (PrototypeClassifier() if args.rules else None)
    videos = _inputs(args.video)
    source = open_source(videos if len(videos) > 1 else videos[0])
    mode = source_mode(source)
    if mode != "stills" and len(videos) > 1:
        source.release()
        raise InvalidInputError("--video: several inputs must all be images or folders of images")
    if mode == "stills" and args.smooth:
        print("photos: --smooth ignored (each photo is analyzed on its own)")
    if mode == "stills" and args.rules:
        print("photos with --rules: the first face found is the neutral of every photo (the rules need the "
              "person's neutral; photos of different people have none)")
    smoothing = OneEuroFilter(args.min_cutoff, args.beta) if args.smooth and mode != "stills" else None
    analyzer = ExpressionAnalyzer(classifier=classifier, smoothing=smoothing, neutral_frames=args.neutral_frames,
                                  crop_shifts=ONE_CROP if args.one_crop else None, stills=mode == "stills",
                                  adapt_neutral=getattr(args, "adapt_neutral", False),
                                  network_every=getattr(args, "network_every", 1))
    live = isinstance(source, CameraSource)
    if live:                             # live: analyze the newest frame, never a backlog
        source = LatestFrameCapture(source, read_timeout=CAMERA_TIMEOUT).start()
    frames, kept = [], []
    total = getattr(source, "frame_count", 0) or 0
    console = Console()                  # a progress line on a terminal: a long video is not silent
    step = max(1, total // max(args.sheet_frames, 1)) if total else 1
    results = run_frames(source, analyzer)       # releases the source (the camera) however this ends
    try:
        for frame_result in results:
            frame, result = frame_result.frame, frame_result.analysis
            frames.append(_frame_json(result))
            if frame.name:
                frames[-1]["image"] = frame.name
            if args.contact_sheet and frame.index % step == 0 and len(kept) < args.sheet_frames:
                caption = f"{frame.index} {result.label or 'no face'}"
                kept.append(draw(frame.rgb, result.landmarks, caption))
            if total:
                console.progress("analyzing", len(frames), total)
            if args.max_frames and len(frames) >= args.max_frames:
                break
    except KeyboardInterrupt:
        if not live:
            raise
        print("stopped: writing the frames analyzed so far")     # Ctrl-C is how a live run ends
    finally:
        results.close()
    kind = ("user_svc" if args.calibration else "prototype_rules" if args.rules else "expression_network")
    # mode: 'stills' = each photo analyzed on its own ('label' is the photo's own, 'filtered' its raw
    # probabilities); 'video' / 'camera' = tracked, and 'label' / 'filtered' come from the temporal filter;
    # network_every: frames per expression-network reading (photos: every one)
    doc = {"schema": 1, "kind": "emotional_avatar.analysis", "source": " ".join(str(v) for v in videos),
           "mode": mode, "network_every": 1 if mode == "stills" else analyzer.network_every,
           "classifier": kind, "classes": list(CLASSES), "feature_names": list(FEATURE_NAMES), "frames": frames}
    inputs = (*videos, args.calibration)
    with atomic_write(args.out, inputs=inputs, what="--out") as f:
        json.dump(doc, f)
    found = sum(fr["face_found"] for fr in frames)
    counts = {c: sum(fr["label"] == c for fr in frames) for c in CLASSES}
    what = "photos (each on its own: no tracking, no temporal filter)" if mode == "stills" else f"frames ({mode})"
    console.line(f"{len(frames)} {what}, face in {found}; labels: " + ", ".join(f"{c} {n}" for c, n in counts.items()))
    if args.contact_sheet and kept:
        ok, encoded = cv2.imencode(Path(args.contact_sheet).suffix,
                                   cv2.cvtColor(contact_sheet(kept), cv2.COLOR_RGB2BGR))
        if not ok:
            raise OutputError(f"--contact-sheet {args.contact_sheet}: OpenCV could not encode the image")
        write_bytes(args.contact_sheet, encoded.tobytes(), inputs, "--contact-sheet")
        print(f"wrote {args.out} and {args.contact_sheet}")
    else:
        print(f"wrote {args.out}")
    return 0
