"""``record``: an expression's displacement set from a clip of the user going from neutral to peak."""

from pathlib import Path

from ..files import check_output
from .options import number

HELP = "record an expression's displacement set (neutral -> peak handle motion) from a video clip"


def add_arguments(parser):
    from ..animation import EXPRESSIONS

    parser.add_argument("--expression", required=True, choices=EXPRESSIONS)
    parser.add_argument("--video", type=Path, required=True, help="clip that starts neutral (or a folder of images)")
    parser.add_argument("--start", type=float, default=0.0, help="first second of the clip (the neutral)")
    parser.add_argument("--end", type=float, default=None, help="last second considered (default: the end)")
    parser.add_argument("--into", type=Path, help="an existing sets file to add to (default: a new one)")
    parser.add_argument("--out", type=Path, required=True, help="sets JSON to write (use with Avatar Set-up)")


def run(args) -> int:
    from ..animation.displacements import load_sets, save_sets
    from ..animation.recording import record_expression
    from ..capture import open_source

    number(args.start, "--start", 0.0)
    number(args.end, "--end", args.start, low_open=True)
    check_output(args.out, inputs=(args.video,))
    sets = load_sets(args.into)[0] if args.into else {}
    recorded, report = record_expression(open_source(str(args.video)), args.expression, args.start, args.end,
                                         description=f"recorded from {args.video.name}")
    sets[args.expression] = recorded
    save_sets(args.out, sets, provenance={"how": "python -m emotional_avatar record"}, inputs=(args.video,))
    print(f"{args.expression}: {report['frames']} frames with a face, peak at {report['peak_time']:.2f} s "
          f"(handle motion {report['peak_motion']:.3f} of the eye span); wrote {args.out}")
    from ..animation.consistency import check_set

    for problem in check_set(recorded):      # written anyway: the user decides, Avatar Set-up warns again
        print(f"warning: {problem}")
    return 0
