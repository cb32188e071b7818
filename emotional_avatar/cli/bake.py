"""``bake``: a recorded video -> keyframes on an avatar (the default one unless --blend is given)."""

from pathlib import Path

from ..errors import InvalidInputError
from ..files import check_outputs
from .console import add_output_options, blender_console, default_log
from .options import integer, number

MAX_GAIN = 100.0          # an emotion weight times the gain drives shape keys; beyond this it is a typo
MAX_FRAME = 1_048_574     # Blender's frame range (MAXFRAME)

HELP = "analyze a video and bake the avatar's expression, detail, mirror and head keyframes (needs Blender)"


def add_arguments(parser):
    parser.add_argument("--video", type=Path, required=True, help="the video to bake (or a folder of images)")
    parser.add_argument("--out", type=Path, required=True, help=".blend file to write")
    parser.add_argument("--avatar", "--blend", dest="blend", default="default",
                        help="a .blend with a set-up avatar, or 'default' (a new scene with the default avatar, "
                        "its accessories and templates; the default)")
    parser.add_argument("--object", help="the avatar object in --blend (default: the only set-up one)")
    parser.add_argument("--calibration", type=Path, help="per-user calibration JSON from 'calibrate'")
    parser.add_argument("--adapt-neutral", action="store_true",
                        help="with --calibration: re-estimate its neutral slowly from frames it calls neutral "
                        "(a calibration from another session, light or day)")
    parser.add_argument("--gain", type=float, default=1.0, help="emotion intensity (default 1)")
    parser.add_argument("--mirror-mix", type=float, default=0.0,
                        help="0 = emphasised expressions, 1 = mirror the user's own motion (default 0)")
    parser.add_argument("--smoothing", type=float, default=0.5, help="weight smoothing 0..0.99 (default 0.5)")
    parser.add_argument("--no-head-rotation", action="store_true", help="do not key the head's rotation")
    parser.add_argument("--no-blink", action="store_true", help="do not key the eyelids (the avatar's eyes stay open)")
    parser.add_argument("--no-gaze", action="store_true", help="do not key the gaze (the avatar's eyes look ahead)")
    parser.add_argument("--no-accessories", action="store_true", help="default avatar without accessories")
    parser.add_argument("--no-templates", action="store_true", help="default avatar without emotional templates")
    parser.add_argument("--key-tolerance", type=float, default=0.0,
                        help="drop keys that linear interpolation reproduces within this (weights 0..1; default 0: "
                        "a key on every frame)")
    parser.add_argument("--render-preview", type=Path, help="also render a contact sheet of baked frames (PNG)")
    parser.add_argument("--frame-start", type=int, default=1)
    parser.add_argument("--one-crop", action="store_true",
                        help="track with one FaceMesh pass a frame (~4 ms faster, a little shakier; default: as "
                        "the preferences say; a calibration keeps the setting it was recorded with)")
    parser.add_argument("--network-every", type=int, metavar="N",
                        help="run the expression network on one frame in N and reuse its reading between (default: "
                        "as the preferences say, every frame without them; with --one-crop and 2, over 100 "
                        "frames/s of analysis on one core)")
    add_output_options(parser, str(default_log("bake")))


def drive_settings(args):
    """The DriveSettings the options ask for (each checked; the field list is DriveSettings' own)."""
    from ..animation.driver import DriveSettings

    number(args.gain, "--gain", 0.0, MAX_GAIN)
    number(args.mirror_mix, "--mirror-mix", 0.0, 1.0)
    number(args.smoothing, "--smoothing", 0.0, 1.0, high_open=True)
    number(args.key_tolerance, "--key-tolerance", 0.0)
    return DriveSettings(gain=args.gain, mirror_mix=args.mirror_mix, smoothing=args.smoothing,
                         head_rotation=not args.no_head_rotation, key_tolerance=args.key_tolerance,
                         blink=not args.no_blink, gaze=not args.no_gaze)


def run(args) -> int:
    from ..landmarks.tracker import ONE_CROP
    from .blender_layer import blender_jobs

    if not args.video.exists():
        raise InvalidInputError(f"no such video: {args.video}")
    settings = drive_settings(args)
    integer(args.frame_start, "--frame-start", -MAX_FRAME, MAX_FRAME)
    integer(args.network_every, "--network-every", 1, 1000)
    if args.adapt_neutral and not args.calibration:
        raise InvalidInputError("--adapt-neutral adapts a calibration's neutral: give --calibration too")
    if args.out.suffix != ".blend":
        raise InvalidInputError("--out must be a .blend file")
    blend = None if args.blend == "default" else Path(args.blend)
    check_outputs({"--out": args.out, "--render-preview": args.render_preview},
                  inputs=(args.video, blend, args.calibration))
    with blender_console(args.verbose, args.log or default_log("bake")) as console:
        jobs = blender_jobs()
        jobs.run_bake(args.video, args.out, blend, args.object, args.calibration, settings, args.frame_start,
                      accessories=not args.no_accessories, templates=not args.no_templates,
                      preview=args.render_preview, log=console.line, progress=console.progress,
                      adapt_neutral=args.adapt_neutral, crop_shifts=ONE_CROP if args.one_crop else None,
                      network_frames=args.network_every)
        console.line("wrote:")
        console.files(p for p in (args.out, args.render_preview) if p is not None)
    return 0
