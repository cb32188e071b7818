"""``demo``: the default avatar into a new .blend, saved, plus a headless preview PNG."""

from pathlib import Path

from ..errors import InvalidInputError
from .console import add_output_options, blender_console

HELP = ("the whole job: default avatar with accessories and templates, a sample video baked onto it, "
        "the .blend saved, a preview and a contact sheet rendered (needs Blender)")


def add_arguments(parser):
    parser.add_argument("--out", type=Path, default=Path("build/demo"),
                        help="output folder for avatar.blend and avatar.png (default: build/demo)")
    parser.add_argument("--engine", choices=("cycles", "eevee", "workbench"), default="cycles",
                        help="render engine (default: cycles, CPU)")
    parser.add_argument("--samples", type=int, default=24, help="render samples (cycles/eevee)")
    parser.add_argument("--resolution", type=int, nargs=2, default=(640, 640), metavar=("W", "H"))
    parser.add_argument("--no-accessories", action="store_true", help="without the default accessories (topknot, eyebrows)")
    parser.add_argument("--no-templates", action="store_true", help="without the emotional face-paint templates")
    parser.add_argument("--video", type=Path, default=None,
                        help="video to bake (default: the sample fetched by set-up, py-feat's sad-to-happy clip)")
    parser.add_argument("--no-bake", action="store_true", help="only build and render the avatar")
    parser.add_argument("--sheet-frames", type=int, default=8, help="baked frames on the contact sheet (0: none)")
    add_output_options(parser, "OUT/blender.log")


def run(args) -> int:
    from .blender_layer import blender_jobs

    if args.samples < 1 or min(args.resolution) < 16:
        raise InvalidInputError("--samples must be >= 1 and --resolution at least 16x16")
    if args.out.exists() and not args.out.is_dir():
        raise InvalidInputError(f"--out {args.out} exists and is not a folder")
    from ..assets.paths import sample_video
    from ..avatar import load_default_avatar

    load_default_avatar()                      # fail early, with the set-up hint, before Blender work
    video = None if args.no_bake else (args.video or sample_video())
    if video is not None and not Path(video).exists():
        raise InvalidInputError(f"no such video: {video}")
    with blender_console(args.verbose, args.log or args.out / "blender.log") as console:
        demo = blender_jobs()
        written = demo.run_demo(args.out, args.engine, args.samples, tuple(args.resolution),
                                not args.no_accessories, not args.no_templates, video, args.sheet_frames,
                                log=console.line, progress=console.progress)
        console.line("wrote:")
        console.files(written.values())
    return 0
