"""``bake``: a recorded video -> keyframes on an avatar (the default one unless --blend is given)."""

from pathlib import Path

from ..errors import InvalidInputError

HELP = "analyse a video and bake the avatar's expression, detail, mirror and head keyframes (needs Blender)"


def add_arguments(parser):
    parser.add_argument("--video", type=Path, required=True, help="the video to bake (or a folder of images)")
    parser.add_argument("--out", type=Path, required=True, help=".blend file to write")
    parser.add_argument("--blend", type=Path, help="a .blend with a set-up avatar (default: a new scene "
                        "with the default avatar and accessories)")
    parser.add_argument("--object", help="the avatar object in --blend (default: the only set-up one)")
    parser.add_argument("--calibration", type=Path, help="per-user calibration JSON from 'calibrate'")
    parser.add_argument("--gain", type=float, default=1.0, help="emotion intensity (default 1)")
    parser.add_argument("--mirror-mix", type=float, default=0.0,
                        help="0 = emphasised expressions, 1 = mirror the user's own motion (default 0)")
    parser.add_argument("--smoothing", type=float, default=0.5, help="weight smoothing 0..0.99 (default 0.5)")
    parser.add_argument("--no-head-rotation", action="store_true", help="do not key the head's rotation")
    parser.add_argument("--no-accessories", action="store_true", help="default avatar without accessories")
    parser.add_argument("--frame-start", type=int, default=1)


def run(args) -> int:
    from ..animation.driver import DriveSettings
    from .blender_layer import import_blender_module

    if not args.video.exists():
        raise InvalidInputError(f"no such video: {args.video}")
    if not 0.0 <= args.mirror_mix <= 1.0 or not 0.0 <= args.smoothing < 1.0 or args.gain < 0:
        raise InvalidInputError("--mirror-mix must be in [0, 1], --smoothing in [0, 1), --gain >= 0")
    if args.out.suffix != ".blend":
        raise InvalidInputError("--out must be a .blend file")
    jobs = import_blender_module("operators.jobs")
    settings = DriveSettings(gain=args.gain, mirror_mix=args.mirror_mix, smoothing=args.smoothing,
                             head_rotation=not args.no_head_rotation)
    jobs.run_bake(args.video, args.out, args.blend, args.object, args.calibration, settings,
                  args.frame_start, accessories=not args.no_accessories)
    return 0
