"""``demo``: the default avatar into a new .blend, saved, plus a headless preview PNG."""

from pathlib import Path

from ..errors import InvalidInputError

HELP = "build a .blend with the default avatar (accessories, set-up) and render a preview PNG (needs Blender)"


def add_arguments(parser):
    parser.add_argument("--out", type=Path, default=Path("build/demo"),
                        help="output folder for avatar.blend and avatar.png (default: build/demo)")
    parser.add_argument("--engine", choices=("cycles", "eevee", "workbench"), default="cycles",
                        help="render engine (default: cycles, CPU)")
    parser.add_argument("--samples", type=int, default=24, help="render samples (cycles/eevee)")
    parser.add_argument("--resolution", type=int, nargs=2, default=(640, 640), metavar=("W", "H"))
    parser.add_argument("--no-accessories", action="store_true", help="without the default beard, moustache, topknot")


def run(args) -> int:
    from .blender_layer import import_blender_module

    if args.samples < 1 or min(args.resolution) < 16:
        raise InvalidInputError("--samples must be >= 1 and --resolution at least 16x16")
    if args.out.exists() and not args.out.is_dir():
        raise InvalidInputError(f"--out {args.out} exists and is not a folder")
    from ..avatar import load_default_avatar

    load_default_avatar()                      # fail early, with the set-up hint, before Blender work
    demo = import_blender_module("operators.demo")
    demo.run_demo(args.out, args.engine, args.samples, tuple(args.resolution), not args.no_accessories)
    return 0
