"""Avatar Set-up and the EA keys on heads the project never saw (issue 14): figures to quote.

Run with the project's bpy environment from the project root:

    .venv/blender45/bin/python bench/foreign_heads.py [--heads remeshed,slit,...] [--renders build/foreign_heads]

The heads are made by code from the default avatar (tests/heads/foreign.py). Per head: vertex count,
set-up seconds (the operator, both renders included), handle rays that missed the mesh, the fixed
fraction; then per EA key at 1.0: inverted triangles (of which around the mouth), worst edge stretch
around the mouth, the smallest inner-lip gap (mm; negative = the lips cross), the motion of the neck
cut and of the back of the head (mm), and the largest motion anywhere.
The issue's bounds: no inverted triangle, lips never cross, neck < 0.5 mm.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--heads", default="", help="comma-separated subset of the heads (default: all); "
                                                    "'default' is the default head itself, for reference")
    parser.add_argument("--renders", default="", help="also write mouth close-ups into this folder")
    args = parser.parse_args(argv)

    import bpy
    from emotional_avatar.cli.blender_layer import register_extension
    from heads.foreign import HEAD_NAMES, build_head, unit_metres
    from heads.measure import EXPRESSION_KEYS, measure_key, rest_lip_gap_mm, set_up, stray_lip_handles

    register_extension()
    names = [n for n in args.heads.split(",") if n] or list(HEAD_NAMES)
    print(f"{'head':<12} {'key':<22} {'inv (mouth)':>11} {'stretch':>7} {'lipgap':>7} {'cross':>5} "
          f"{'neck mm':>8} {'back mm':>8} {'max mm':>7}")
    for name in names:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        obj = build_head(name)
        head = set_up(obj, unit_metres(obj))
        print(f"{name:<12} {len(head.rest)} vertices, set-up {head.seconds:.1f} s, {head.rays_missed} of 100 "
              f"rays missed, {100 * head.fixed_fraction:.1f}% fixed, neck cut {len(head.neck)} vertices, "
              f"back {len(head.back)} vertices, rest lip gap {rest_lip_gap_mm(head):.2f} mm, "
              f"inner-lip pairs off the lips (upper, lower, mm from the mouth) {stray_lip_handles(head)}")
        for key in EXPRESSION_KEYS:
            m = measure_key(head, key)
            print(f"{name:<12} {key:<22} {m.inverted:>4} ({m.inverted_mouth:>4}) {m.mouth_stretch:>7.2f} "
                  f"{m.lip_gap_mm:>7.2f} {'YES' if m.lips_cross else 'no':>5} {m.neck_mm:>8.2f} "
                  f"{m.back_mm:>8.2f} {m.face_mm:>7.2f}")
        if args.renders:
            from heads.closeups import render_closeups

            start = time.perf_counter()
            paths = render_closeups(head, Path(args.renders) / name)
            print(f"{name:<12} {len(paths) - 1} close-ups in {time.perf_counter() - start:.1f} s: {paths[-1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
