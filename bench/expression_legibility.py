"""Are the avatar's expression keys legible? Issue 14's measure, on the product's own keys.

Run with the project's bpy environment from the project root:

    .venv/blender45/bin/python bench/expression_legibility.py [--accessories default|none|beard,eyebrows]
        [--size 512] [--samples 16] [--out build/legibility] [--weights 0.5,1.0] [--yaws=-15,0,15]
        [--keys neutral,happy,angry,surprised,sad] [--sheet docs/expressions_closeup.png]

What a user gets: the default avatar (Add Default Avatar), Avatar Set-up (the shipped displacement sets
through the basis B, the keys "EA happy" ...), the accessories (Add Default Accessories), the head turned
as live mode turns it (the face object's rotation about its neck pivot). Every EA expression key at each
weight, every yaw, Workbench (studio light, material colours) and Cycles (three area lights, 16 samples,
denoised) at ``--size`` pixels.

Each render goes through the camera-frame pipeline: ``FaceTracker.process_image``, then
1. the project's person-independent network (``NetworkClassifier``: face-api.js's FaceExpressionNet,
   pooled into the five classes), and
2. the geometry rules (``PrototypeClassifier``) against the frontal Workbench neutral render.
Printed: per key and weight, the share of renders each judge reads as the key's class, and the mean
P(class). Close-ups of the mouth and brows at full resolution go to ``--out``.

Run by ``bench/run_all.py --only expression_legibility`` it hands its figures over (bench/figures.py), per
engine, key and weight: ``{engine}_{key}_{weight}_hits`` / ``_renders`` (the network's reads, over the yaws),
``rules_{engine}_{key}_{weight}_hits``; per render ``{engine}_{key}_{weight}_{yaw}_read`` (the network's top
class); over both engines ``p_net_{key}_{weight}`` / ``p_rules_{key}_{weight}``; and ``net_full_hits`` /
``net_full_renders`` (every key at full weight, and neutral).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import figures  # noqa: E402

EXPRESSION_KEYS = ("neutral", "happy", "angry", "surprised", "sad")


def build_scene(accessories: tuple[str, ...]):
    import bpy
    from emotional_avatar.cli.blender_layer import import_blender_module, register_extension

    register_extension()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    face = bpy.context.view_layer.objects.active
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    if accessories:
        flags = {n: n in accessories for n in ("beard", "moustache", "topknot", "eyebrows")}
        assert bpy.ops.avatar.add_default_accessories(**flags) == {'FINISHED'}
    preview = import_blender_module("operators.adapters.preview")
    preview.add_camera_and_lights(bpy.context.scene, face)
    return face, preview


def set_expression(face, name: str, weight: float) -> None:
    """Every EA key to 0 but ``EA name`` (on the face and its accessories)."""
    for obj in (face, *face.children):
        if obj.type != 'MESH' or obj.data.shape_keys is None:      # the head turn's empty has no data
            continue
        for key in obj.data.shape_keys.key_blocks[1:]:
            if key.name.startswith("EA "):
                key.value = weight if key.name == f"EA {name}" else 0.0


def render(scene, engine: str, size: int, samples: int, preview, path: Path) -> np.ndarray:
    import bpy
    import cv2

    preview.configure_render(scene, engine, (size, size), samples)
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return cv2.imread(str(path))[:, :, ::-1].copy()


def close_up(rgb: np.ndarray, landmarks: np.ndarray) -> np.ndarray:
    """The brows-to-chin band at full resolution (no scaling): where tearing and smirks show."""
    x0, y0 = np.floor(landmarks[:, :2].min(axis=0)).astype(int)
    x1, y1 = np.ceil(landmarks[:, :2].max(axis=0)).astype(int)
    pad = int(0.08 * (x1 - x0))
    h, w = rgb.shape[:2]
    return rgb[max(y0 - pad, 0):min(y1 + pad, h), max(x0 - pad, 0):min(x1 + pad, w)]


def write_sheet(path: Path, close_ups: list[Path], height: int = 360) -> None:
    """The close-ups side by side, each scaled to ``height`` pixels (a missing one: no face was found)."""
    import cv2

    images = [cv2.imread(str(p)) for p in close_ups if p.exists()]
    row = [cv2.resize(im, (round(im.shape[1] * height / im.shape[0]), height), interpolation=cv2.INTER_AREA)
           for im in images]
    cv2.imwrite(str(path), np.hstack(row))
    print(f"wrote {path} ({len(row)} close-ups)")


def hand_over(rows, accessories, args, engines, weights, yaws, classes) -> None:
    """The figures to run_all (bench/figures.py); a render without a face found counts as a miss."""
    setting = (f"the default avatar after Avatar Set-up, accessories {', '.join(accessories) or 'none'}, "
               f"{args.size} px")
    judged = "judged by the project's network (FaceTracker, then face-api.js's FaceExpressionNet, five classes)"
    listing = f"(classes: {', '.join(classes)}; -1: no face found)"
    full = max(weights)
    for name in (n for n in EXPRESSION_KEYS if any(r[1] == n for r in rows)):
        k = classes.index(name)
        for weight in ([0.0] if name == "neutral" else weights):
            key = f"'EA {name}' at {weight:.1f}" if name != "neutral" else "every EA key at 0 (neutral)"
            for engine in engines:
                mine = [r for r in rows if r[0] == engine and r[1] == name and r[2] == weight]
                where = f"{key}, {engine}, yaws {', '.join(f'{y:+.0f}' for y in yaws)} degrees, {setting}"
                hits = lambda j: sum(r[j] is not None and int(np.argmax(r[j])) == k for r in mine)   # noqa: E731
                figures.value(f"{engine}_{name}_{weight:.1f}_hits", hits(4), "renders",
                              f"renders read as the key's class, {where}; {judged}")
                figures.value(f"{engine}_{name}_{weight:.1f}_renders", len(mine), "renders", f"renders of {where}")
                figures.value(f"rules_{engine}_{name}_{weight:.1f}_hits", hits(5), "renders",
                              f"renders read as the key's class, {where}; judged by the geometry rules "
                              "(PrototypeClassifier) against the frontal Workbench neutral render")
                for r in mine:
                    figures.value(f"{engine}_{name}_{weight:.1f}_{r[3]:+.0f}_read",
                                  -1 if r[4] is None else int(np.argmax(r[4])), "class",
                                  f"the network's top class of one render: {key}, {engine}, yaw {r[3]:+.0f} degrees, "
                                  f"{setting} {listing}")
            found = [r for r in rows if r[1] == name and r[2] == weight and r[4] is not None]
            both = f"{key}, {' + '.join(engines)}, yaws {', '.join(f'{y:+.0f}' for y in yaws)} degrees, {setting}"
            if found:
                figures.value(f"p_net_{name}_{weight:.1f}", float(np.mean([r[4][k] for r in found])), "probability",
                              f"mean P(the key's class) over the renders with a face found, {both}; {judged}")
                figures.value(f"p_rules_{name}_{weight:.1f}", float(np.mean([r[5][k] for r in found])), "probability",
                              f"mean P(the key's class) by the geometry rules, {both}")
    at_full = [r for r in rows if r[2] == full or r[1] == "neutral"]
    hits = sum(r[4] is not None and int(np.argmax(r[4])) == classes.index(r[1]) for r in at_full)
    every = (f"every EA key at {full:.1f} and neutral, {' + '.join(engines)}, yaws "
             f"{', '.join(f'{y:+.0f}' for y in yaws)} degrees, {setting}")
    figures.value("net_full_hits", hits, "renders", f"renders read as their key, {every}; {judged}")
    figures.value("net_full_renders", len(at_full), "renders", f"renders of {every}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--accessories", default="default",
                        help="'default' (Add Default Accessories' defaults: topknot, eyebrows), 'all', 'none', or a comma list of beard,moustache,topknot,eyebrows")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--weights", default="0.5,1.0")
    parser.add_argument("--yaws", default="-15,0,15")
    parser.add_argument("--engines", default="workbench,cycles")
    parser.add_argument("--keys", default=",".join(EXPRESSION_KEYS),
                        help="comma list of the keys to render (neutral is the reference and always rendered)")
    parser.add_argument("--out", type=Path, default=Path("build/legibility"))
    parser.add_argument("--sheet", type=Path, help="the first engine's frontal close-ups at the highest weight, "
                        "side by side at 360 px high, into this PNG (the README's docs/expressions_closeup.png)")
    args = parser.parse_args(argv)
    keys = [k for k in EXPRESSION_KEYS if k in args.keys.split(",") or k == "neutral"]

    import cv2
    from emotional_avatar.appearance.model import AppearanceModel
    from emotional_avatar.expression import CLASSES
    from emotional_avatar.expression.features import features, make_neutral
    from emotional_avatar.expression.prototypes import PrototypeClassifier
    from emotional_avatar.landmarks import FaceTracker

    names = {"default": ("topknot", "eyebrows"), "all": ("beard", "moustache", "topknot", "eyebrows"), "none": ()}.get(
        args.accessories, tuple(n for n in args.accessories.split(",") if n))
    weights = [float(w) for w in args.weights.split(",")]
    yaws = [float(y) for y in args.yaws.split(",")]
    engines = args.engines.split(",")
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    face, preview = build_scene(names)
    import bpy

    scene = bpy.context.scene
    tracker, net, rules = FaceTracker(), AppearanceModel(), PrototypeClassifier()

    def look(engine, name, weight, yaw, tag):
        set_expression(face, name, weight)
        face.rotation_mode = 'XYZ'
        face.rotation_euler = (face.rotation_euler[0], face.rotation_euler[1], math.radians(yaw))
        path = args.out / f"{tag}_{engine}_{name}_{weight:.1f}_{yaw:+.0f}.png"
        rgb = render(scene, engine, args.size, args.samples, preview, path)
        tracker.reset()
        result = tracker.process_image(rgb)
        if not result.face_found:
            return rgb, None, None
        return rgb, result.landmarks, net.read(rgb, result.landmarks).probabilities

    base_rotation = tuple(face.rotation_euler)
    _, neutral_marks, _ = look("workbench", "neutral", 0.0, 0.0, "ref")
    neutral = make_neutral(neutral_marks)
    rows = []
    for engine in engines:
        for name in keys:
            for weight in ([0.0] if name == "neutral" else weights):
                for yaw in yaws:
                    rgb, marks, p_net = look(engine, name, weight, yaw, "r")
                    if marks is None:
                        rows.append((engine, name, weight, yaw, None, None, None))
                        continue
                    x, _ = features(marks, neutral)
                    p_rules = rules.predict_proba(x[None])[0]
                    rows.append((engine, name, weight, yaw, p_net, p_rules, marks))
                    if yaw == 0 and weight in (0.0, max(weights)):
                        cv2.imwrite(str(args.out / f"closeup_{engine}_{name}.png"), close_up(rgb, marks)[:, :, ::-1])
    seconds = time.perf_counter() - t0
    face.rotation_euler = base_rotation
    if args.sheet:
        write_sheet(args.sheet, [args.out / f"closeup_{engines[0]}_{name}.png" for name in keys])

    print(f"expression legibility: accessories {','.join(names) or 'none'}, {args.size} px, "
          f"engines {','.join(engines)}, yaws {yaws}; {len(rows)} renders in {seconds:.0f} s")
    print(f"{'key':<10} {'weight':>6} {'net reads':>10} {'P_net':>6} {'rules reads':>12} {'P_rules':>8}   net's top class per render")
    totals = {"net": [0, 0], "rules": [0, 0]}
    for name in keys:
        for weight in ([0.0] if name == "neutral" else weights):
            mine = [r for r in rows if r[1] == name and r[2] == weight]
            found = [r for r in mine if r[4] is not None]
            k = CLASSES.index(name)
            net_hits = sum(int(np.argmax(r[4]) == k) for r in found)
            rule_hits = sum(int(np.argmax(r[5]) == k) for r in found)
            if weight == max(weights) or name == "neutral":
                totals["net"][0] += net_hits
                totals["rules"][0] += rule_hits
                totals["net"][1] += len(mine)
                totals["rules"][1] += len(mine)
            tops = " ".join(CLASSES[int(np.argmax(r[4]))][:3] if r[4] is not None else "---" for r in mine)
            p_net = np.mean([r[4][k] for r in found]) if found else float("nan")
            p_rules = np.mean([r[5][k] for r in found]) if found else float("nan")
            print(f"{name:<10} {weight:>6.1f} {net_hits:>4}/{len(mine):<5} {p_net:>6.2f} {rule_hits:>6}/{len(mine):<5} "
                  f"{p_rules:>8.2f}   {tops}")
    hand_over(rows, names, args, engines, weights, yaws, CLASSES)
    for judge, (hit, n) in totals.items():
        print(f"{judge}: {hit}/{n} = {hit / max(n, 1):.2f} of renders at full weight (and neutral) read as their key")
    return 0


if __name__ == "__main__":
    sys.exit(main())
