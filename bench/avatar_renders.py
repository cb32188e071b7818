"""Recognition on renders of the default avatar (issue 4): the paper's Fig. 8 on synthetic faces.

Run with the project's bpy environment from the project root:

    .venv/blender45/bin/python bench/avatar_renders.py [--per-class 24] [--cycles-per-class 8] [--size 384]
        [--sheet docs/avatar_render_eval.png]

The default avatar (``operators/adapters/avatar.py``) is driven by its ARKit face-unit shape keys with the same
recipes the animation uses (``emotional_avatar/animation/recipes.py: RECIPES``, every unit at its peak
weight times one intensity drawn from 60-100%; neutral = all units 0). Every render has its own head pose
(yaw +-20, pitch +-10, roll +-5 degrees, turned about the neck) and light: Workbench with one of six studio
lights, rotated, on a surface colour from pale to dark skin; Cycles (8 samples, denoised) with the key
light moved by +-60 degrees azimuth / +-25 elevation, key and fill energies x0.4-2 and a colour temperature
of 2700-7500 K. Renders are cached under build/avatar_renders/ (keyed by every parameter), with the
features and landmarks of a run (features_<size>_seed<seed>.npz) for further analysis.

Each render goes through the same pipeline as a camera frame: ``FaceTracker.process_image`` ->
``features`` (head pose removed against the neutral) -> classifier.
1. Person-independent rules (``PrototypeClassifier``), neutral = the avatar's frontal neutral render
   (Workbench, default light), as a user starts by looking at the camera.
2. Per-user SVC (``UserClassifier``, the same neutral) calibrated on some renders and tested on others
   that differ in pose and light: alternate renders; Workbench -> Cycles; small head turns -> large ones.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from dataclasses import asdict

import numpy as np

from common import ROOT, one_thread, report

CACHE = ROOT / "build" / "avatar_renders"
SKIN = ((0.85, 0.66, 0.56), (0.78, 0.55, 0.45), (0.62, 0.42, 0.30), (0.42, 0.27, 0.18))


def sample_renders(per_class: int, cycles_per_class: int, seed: int):
    """Render specifications: (engine, label, intensity, (yaw, pitch, roll), Light) per render."""
    from emotional_avatar.expression import CLASSES

    STUDIO_LIGHTS, Light = studio_module().STUDIO_LIGHTS, studio_module().Light

    rng = np.random.default_rng(seed)
    specs = []
    for engine, count in (("workbench", per_class), ("cycles", cycles_per_class)):
        for i in range(count):
            for label in CLASSES:
                intensity = 0.0 if label == "neutral" else float(rng.uniform(0.6, 1.0))
                pose = (float(rng.uniform(-20, 20)), float(rng.uniform(-10, 10)), float(rng.uniform(-5, 5)))
                if engine == "workbench":
                    light = Light(studio_light=STUDIO_LIGHTS[int(rng.integers(len(STUDIO_LIGHTS)))],
                                  studio_rotation=float(rng.uniform(-90, 90)),
                                  surface=SKIN[int(rng.integers(len(SKIN)))])
                else:
                    light = Light(key_energy=float(rng.uniform(0.4, 2.0)), key_azimuth=float(rng.uniform(-60, 60)),
                                  key_elevation=float(rng.uniform(-25, 25)),
                                  fill_energy=float(rng.uniform(0.4, 2.0)), kelvin=float(rng.uniform(2700, 7500)))
                specs.append((engine, label, intensity, pose, light))
    return specs


def studio_module():
    """The Blender-layer helper (operators/expression_render.py), imported without registering anything."""
    from emotional_avatar.cli.blender_layer import import_blender_module

    return import_blender_module("operators.adapters.expression_render")


def unit_weights(label: str, intensity: float) -> dict[str, float]:
    """Face-unit weights of an expression: the animation recipe's peaks times ``intensity``."""
    from emotional_avatar.animation.recipes import RECIPES

    return {unit: peak * intensity for unit, (peak, _, _) in RECIPES.get(label, {}).items()}


class Renderer:
    """One ``ExpressionStudio`` per engine, renders cached as PNGs named by a hash of their parameters."""

    def __init__(self, size: int, samples: int):
        self.size, self.samples, self.studios, self.rendered, self.seconds = size, samples, {}, 0, 0.0
        self.version = studio_module().STUDIO_VERSION          # the avatar's look (eyebrows since 2)

    def __call__(self, engine, label, intensity, pose, light):
        import cv2

        weights = unit_weights(label, intensity)
        key = json.dumps([self.version, engine, self.size, self.samples, sorted(weights.items()), pose,
                          asdict(light)])
        path = CACHE / engine / f"{label}_{hashlib.sha1(key.encode()).hexdigest()[:12]}.png"
        if not path.exists():
            if engine not in self.studios:
                self.studios[engine] = studio_module().ExpressionStudio(engine, self.size, self.samples)
            studio = self.studios[engine]
            studio.set_units(weights)
            studio.set_pose(*pose)
            studio.set_light(light)
            path.parent.mkdir(parents=True, exist_ok=True)
            start = time.perf_counter()
            studio.render(str(path))
            self.seconds += time.perf_counter() - start
            self.rendered += 1
        return cv2.imread(str(path))[:, :, ::-1].copy(), path

    def close(self):
        for studio in self.studios.values():
            studio.close()


def contact_sheet(images, captions, out, tile=160, columns=10):
    import cv2

    tiles = []
    for rgb, caption in zip(images, captions):
        h, w = rgb.shape[:2]
        crop = rgb[int(0.12 * h): int(0.82 * h), int(0.15 * w): int(0.85 * w)]      # the face, not the neck
        face = cv2.resize(crop[:, :, ::-1], (tile, tile), interpolation=cv2.INTER_AREA)
        strip = np.zeros((32, tile, 3), np.uint8)                                  # captions below the face
        for line, text in enumerate(caption.split("\n")):
            cv2.putText(strip, text, (4, 13 + 14 * line), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 1,
                        cv2.LINE_AA)
        tiles.append(np.vstack([face, strip]))
    while len(tiles) % columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i:i + columns]) for i in range(0, len(tiles), columns)]
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), np.vstack(rows), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print(f"wrote {out}")


def add_render_arguments(parser) -> None:
    """The options every render bench shares: image size, Cycles samples, the random draw."""
    parser.add_argument("--size", type=int, default=384)
    parser.add_argument("--samples", type=int, default=8, help="Cycles samples")
    parser.add_argument("--seed", type=int, default=0)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--per-class", type=int, default=24, help="Workbench renders per class")
    parser.add_argument("--cycles-per-class", type=int, default=8, help="Cycles renders per class")
    add_render_arguments(parser)
    parser.add_argument("--sheet", default=str(CACHE / "sheet.png"), help="contact sheet PNG")
    args = parser.parse_args()

    one_thread()
    from emotional_avatar.expression import CLASSES
    from emotional_avatar.expression.calibration import UserClassifier, cross_validate
    from emotional_avatar.expression.features import FEATURE_NAMES, make_neutral, measure_frames
    from emotional_avatar.expression.prototypes import PrototypeClassifier
    from emotional_avatar.appearance import AppearanceModel, NetworkClassifier
    from emotional_avatar.landmarks import FaceTracker

    appearance = AppearanceModel()
    expression_render = studio_module()
    classes = list(CLASSES)
    render = Renderer(args.size, args.samples)
    tracker = FaceTracker()
    try:
        neutral_rgb, _ = render("workbench", "neutral", 0.0, (0.0, 0.0, 0.0), expression_render.Light())
        result = tracker.process_image(neutral_rgb)
        if not result.face_found:
            raise SystemExit("no face found in the neutral render")
        neutral = make_neutral(result.landmarks)
        specs = sample_renders(args.per_class, args.cycles_per_class, args.seed)
        images, found = [], np.zeros(len(specs), bool)
        X = np.full((len(specs), len(FEATURE_NAMES)), np.nan)
        marks = np.full((len(specs), 468, 3), np.nan)
        net = np.full((len(specs), 7), np.nan)
        start = time.perf_counter()
        for i, spec in enumerate(specs):
            rgb, _ = render(*spec)
            images.append(rgb)
            result = tracker.process_image(rgb)
            found[i] = result.face_found
            if result.face_found:
                marks[i] = result.landmarks
                net[i] = appearance.read(rgb, result.landmarks).net_probabilities
        print(f"{len(specs)} renders ({render.rendered} new, {render.seconds:.0f} s rendering; "
              f"{time.perf_counter() - start:.0f} s in all), {args.size}x{args.size}; face found in {found.sum()}")
    finally:
        render.close()

    head = np.full((len(specs), 3), np.nan)              # head pose as estimated (degrees), for the SVC
    X[found], head[found] = measure_frames(marks[found], neutral)
    engine = np.array([s[0] for s in specs])
    labels = np.array([s[1] for s in specs])
    pose = np.array([s[3] for s in specs])
    np.savez(CACHE / f"features_{args.size}_seed{args.seed}.npz", X=X, labels=labels, engine=engine, pose=pose, found=found, marks=marks, net=net,
             intensity=np.array([s[2] for s in specs]), neutral=neutral.landmarks)
    predicted = np.full(len(specs), "none", dtype=object)
    rules = PrototypeClassifier()
    predicted[found] = rules.predict(X[found])
    report("person-independent rules, neutral = frontal neutral render: all renders", labels, predicted, classes)
    for name in ("workbench", "cycles"):
        keep = engine == name
        report(f"rules: {name} renders", labels[keep], predicted[keep], classes)
    turn = np.abs(pose[:, 0])
    for low, high in ((0, 10), (10, 20.01)):
        keep = (turn >= low) & (turn < high)
        print(f"rules, |yaw| in [{low}, {high:.0f}): accuracy {np.mean(predicted[keep] == labels[keep]):.3f} "
              f"(n={keep.sum()})")

    by_net = np.full(len(specs), "none", dtype=object)
    by_net[found] = np.array(classes)[NetworkClassifier().predict_proba(None, net[found]).argmax(axis=1)]
    report("person-independent expression network (shipped default): all renders", labels, by_net, classes)

    intensity = np.array([s[2] for s in specs])
    strong = intensity >= 0.8
    print(f"rules, expressions at 60-80% of the recipe: accuracy "
          f"{np.mean(predicted[~strong & (labels != 'neutral')] == labels[~strong & (labels != 'neutral')]):.3f}; "
          f"at 80-100%: {np.mean(predicted[strong] == labels[strong]):.3f}")

    index = np.arange(len(specs))
    splits = {
        "alternate renders (even -> odd)": (index % 2 == 0, index % 2 == 1),
        "Workbench -> Cycles": (engine == "workbench", engine == "cycles"),
        "|yaw| < 10 -> |yaw| >= 10": (turn < 10, turn >= 10),
    }
    svc_predicted = {}
    for name, (train, test) in splits.items():
        train, test = train & found, test
        ok = found[test]
        for kind, A in (("geometry + network", net), ("geometry only", None)):
            clf = UserClassifier(neutral, X[train], labels[train], appearance=None if A is None else A[train],
                                 head_pose=head[train])
            out = np.full(test.sum(), "none", dtype=object)
            probabilities = clf.predict_proba(X[test][ok], None if A is None else A[test][ok], head[test][ok])
            out[ok] = np.array(classes)[probabilities.argmax(axis=1)]
            if A is not None:
                svc_predicted[name] = (test, out)
            report(f"per-user SVC ({kind}), {name}: train {train.sum()} / test {test.sum()} (C={clf.C:g})",
                   labels[test], out, classes)
            weak = ~strong[test] & (labels[test] != "neutral")
            print(f"  expressions at 60-80%: accuracy {np.mean(out[weak] == labels[test][weak]):.3f} "
                  f"(n={weak.sum()}); at 80-100%: {np.mean(out[strong[test]] == labels[test][strong[test]]):.3f} "
                  f"(n={strong[test].sum()})")
    print("\ncalibration report (5-fold CV over all renders, geometry + network)\n"
          + cross_validate(X[found], labels[found], appearance=net[found]).text())

    # contact sheet: two renders per class and engine, with the rules' and the SVC's answers
    test, out = svc_predicted["alternate renders (even -> odd)"]
    svc = dict(zip(index[test], out))
    pick = [i for name in ("workbench", "cycles") for c in classes
            for i in index[(engine == name) & (labels == c) & (index % 2 == 1)][:1]]
    captions = [f"{labels[i]} {engine[i][0].upper()} y{pose[i, 0]:+.0f} p{pose[i, 1]:+.0f}\n"
                f"N:{by_net[i]} S:{svc.get(i, '-')}" for i in pick]
    from pathlib import Path

    contact_sheet([images[i] for i in pick], captions, Path(args.sheet), columns=len(classes))


if __name__ == "__main__":
    sys.exit(main())
