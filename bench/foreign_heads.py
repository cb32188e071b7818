"""Avatar Set-up and the EA keys on heads the project never saw (issue 14): figures to quote.

Run with the project's bpy environment from the project root:

    .venv/blender45/bin/python bench/foreign_heads.py [--heads remeshed,slit,...] [--renders build/foreign_heads]

The heads are made by code from the default avatar (tests/heads/foreign.py). Per head: vertex count,
set-up seconds (the operator, both renders included), handle rays that missed the mesh, the fixed
fraction; then per EA key at 1.0: inverted triangles (of which around the mouth), worst edge stretch
around the mouth, the smallest inner-lip gap (mm; negative = the lips cross), the motion of the neck
cut and of the back of the head (mm), and the largest motion anywhere.
The issue's bounds: no inverted triangle, lips never cross, neck < 0.5 mm. On the default head it also
measures the base mesh's own artists' face units (its ARKit keys at 1.0): the mouth stretch of their widest
jaw (jawOpen) is where the mouth-stretch bound (4.0) comes from.

Run by ``bench/run_all.py --only foreign_heads`` it hands every figure over (bench/figures.py): per head
``{head}_vertices``, ``{head}_setup_s`` (one unpinned timing on a shared machine), ``{head}_fixed``,
``{head}_inverted`` (worst over the keys) and per key ``{head}_{key}_inverted``, ``{head}_mouth_stretch``,
``{head}_lips_cross``, ``{head}_neck_cut_mm``, ``{head}_back_mm``; and ``artists_*`` on the default head.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))

import figures  # noqa: E402

#: how each head is made (tests/heads/foreign.py), for the figures' ``what``
MADE = {"default": "the default avatar's head itself, bare (no materials, no face units)",
        "remeshed": "the default head voxel-remeshed (closed mouth)", "dense": "the default head decimated, then "
        "subdivided twice", "reshaped": "the default head in other proportions, stored in metres, Z up",
        "slit": "the default head without its mouth bag (a slit), with loose eyeballs and teeth",
        "centimetres": "the default head in centimetres, Y up", "mask": "the front of the default face only"}


def slug(key: str) -> str:
    """ "EA detail mouth open" -> "mouth_open": the key's part of a figure's name."""
    return key.removeprefix("EA ").removeprefix("detail ").replace(" ", "_")


def hand_over(name: str, head, measures: dict) -> None:
    """The head's figures to run_all: set-up, then each key's checks and the worst over the keys."""
    made = f"{name} head ({MADE.get(name, name)}; tests/heads/foreign.py), {len(head.rest)} vertices"
    figures.value(f"{name}_vertices", len(head.rest), "vertices", made)
    figures.value(f"{name}_setup_s", head.seconds, "s", f"Avatar Set-up through the operator on the {made} (both "
                  "renders, landmarks, 100 handles ray-cast, basis, keys); one unpinned run on a shared 2-core "
                  "machine with other jobs on it: a timing, not an accuracy")
    figures.value(f"{name}_rays_missed", head.rays_missed, "rays", f"handle rays of 100 that missed the mesh, {made}")
    figures.value(f"{name}_fixed", head.fixed_fraction, "fraction", f"share of the vertices set-up holds fixed, {made}")
    from emotional_avatar.cli.blender_layer import import_blender_module

    figures.value(f"{name}_ks", import_blender_module("operators.adapters.rig").read_rig(head.obj).ks, "weight", "the thin-shell "
                  "stretching weight set-up kept (0.1 unless a key folded with it: emotional_avatar/animation/"
                  f"fold_free.py), {made}")
    figures.value(f"{name}_neck_vertices", len(head.neck), "vertices", f"the neck cut (a mask's rim), {made}")
    figures.value(f"{name}_back_vertices", len(head.back), "vertices",
                  f"the back of the skull (none on a mask), {made}")
    every = f"each EA expression key at 1.0 alone ({', '.join(measures)}), {made}"
    for key, m in measures.items():
        figures.value(f"{name}_{slug(key)}_inverted", m.inverted, "triangles", f"inverted triangles, '{key}' at "
                      f"1.0 alone, {made}")
        figures.value(f"{name}_{slug(key)}_inverted_mouth", m.inverted_mouth, "triangles", f"inverted triangles "
                      f"around the mouth, '{key}' at 1.0 alone, {made}")
    worst = lambda field: max(getattr(m, field) for m in measures.values())   # noqa: E731
    figures.value(f"{name}_inverted", worst("inverted"), "triangles", f"inverted triangles, the worst of {every}")
    figures.value(f"{name}_mouth_stretch", worst("mouth_stretch"), "ratio", "worst edge stretch (deformed over "
                  f"rest length) around the mouth, the worst of {every}")
    figures.value(f"{name}_lips_cross", sum(m.lips_cross for m in measures.values()), "keys", "keys whose inner "
                  f"lips cross (or have no lip pair to judge), of {every}")
    figures.value(f"{name}_neck_cut_mm", worst("neck_mm"), "mm", f"largest motion of the neck cut (a mask's rim), "
                  f"the worst of {every}")
    figures.value(f"{name}_back_mm", worst("back_mm"), "mm", f"largest motion of the back of the head (0 when it "
                  f"has none), the worst of {every}")


def artists_units(head) -> None:
    """The base mesh's own face units (its ARKit keys at 1.0) on the default head: the bounds' origin."""
    import numpy as np
    from emotional_avatar.avatar import load_default_avatar
    from emotional_avatar.deform import quality

    avatar = load_default_avatar()
    assert np.allclose(avatar.head.vertices, head.rest), "the default head is the avatar's head, vertex for vertex"
    stretch, back = {}, {}
    for unit in sorted(avatar.face_units):
        shape = head.rest + avatar.face_unit_dense(unit)
        stretch[unit] = quality.edge_stretch(head.rest, shape, head.edges, head.mouth)
        back[unit] = quality.region_motion(head.rest, shape, head.back) * head.unit_mm
    widest = max(stretch, key=stretch.get)
    print(f"artists' face units on the default head ({len(stretch)}): widest mouth stretch {stretch[widest]:.2f} "
          f"({widest}), jawOpen {stretch['jawOpen']:.2f}; back of the head moves at most {max(back.values()):.2f} mm")
    what = (f"the base mesh's own face units (its {len(stretch)} ARKit keys at 1.0, as MakeHuman's artists made "
            "them) on the default head, with the regions of its set-up")
    figures.value("artists_jawOpen_mouth_stretch", stretch["jawOpen"], "ratio", "worst edge stretch around the "
                  f"mouth of jawOpen, {what}")
    figures.value("artists_mouth_stretch", stretch[widest], "ratio", f"worst edge stretch around the mouth, the "
                  f"worst unit ({widest}) of {what}")
    figures.value("artists_back_mm", max(back.values()), "mm", f"largest motion of the back of the head, the "
                  f"worst unit of {what}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--heads", default="", help="comma-separated subset of the heads (default: all, the "
                        "default head first); 'default' is the default head itself, for reference")
    parser.add_argument("--renders", default="", help="also write mouth close-ups into this folder")
    parser.add_argument("--sheet", type=Path, help="with --renders: the heads' close-up rows stacked into this PNG, "
                        "each labelled with its head (the README's docs/foreign_heads.png)")
    args = parser.parse_args(argv)
    sheets = []

    import bpy
    from emotional_avatar.cli.blender_layer import register_extension
    from heads.foreign import HEAD_NAMES, build_head, unit_metres
    from heads.measure import EXPRESSION_KEYS, measure_key, rest_lip_gap_mm, set_up, stray_lip_handles

    register_extension()
    names = [n for n in args.heads.split(",") if n] or ["default", *HEAD_NAMES]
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
        measures = {}
        for key in EXPRESSION_KEYS:
            m = measures[key] = measure_key(head, key)
            print(f"{name:<12} {key:<22} {m.inverted:>4} ({m.inverted_mouth:>4}) {m.mouth_stretch:>7.2f} "
                  f"{m.lip_gap_mm:>7.2f} {'YES' if m.lips_cross else 'no':>5} {m.neck_mm:>8.2f} "
                  f"{m.back_mm:>8.2f} {m.face_mm:>7.2f}")
        hand_over(name, head, measures)
        if name == "default":
            artists_units(head)
        if args.renders:
            from heads.closeups import render_closeups

            start = time.perf_counter()
            paths = render_closeups(head, Path(args.renders) / name)
            print(f"{name:<12} {len(paths) - 1} close-ups in {time.perf_counter() - start:.1f} s: {paths[-1]}")
            sheets.append((name, paths[-1]))
    if args.sheet and sheets:
        stack_sheets(sheets, args.sheet)
        print(f"wrote {args.sheet}")
    return 0


def stack_sheets(sheets: list, out: Path) -> None:
    """The heads' close-up rows one under another, each with its head's name in its top-left corner, at half
    size (a README image; the full-size close-ups stay beside the rows' sheets)."""
    import cv2
    import numpy as np

    rows = []
    for name, path in sheets:
        row = cv2.imread(str(path))
        cv2.putText(row, name, (12, 34), cv2.FONT_HERSHEY_SIMPLEX, 1.0, (255, 255, 255), 2, cv2.LINE_AA)
        rows.append(row)
    width = min(r.shape[1] for r in rows)
    out.parent.mkdir(parents=True, exist_ok=True)
    sheet = np.vstack([cv2.resize(r, (width, r.shape[0] * width // r.shape[1])) for r in rows])
    half = cv2.resize(sheet, (sheet.shape[1] // 2, sheet.shape[0] // 2), interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(out), half, [cv2.IMWRITE_PNG_COMPRESSION, 9])


if __name__ == "__main__":
    raise SystemExit(main())
