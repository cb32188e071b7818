"""Per-user recognition on the default avatar, the way a user calibrates: one session = one light.

Run with the project's bpy environment from the project root:

    .venv/blender45/bin/python bench/avatar_sessions.py [--sessions 4] [--per-class 20] [--seed 0]

``bench/avatar_renders.py`` draws a new light for every render, which no calibration ever sees: a user
records the calibration and then plays in the same room, under the same lamps. Here a *session* keeps one
engine and one light (drawn from the same ranges as avatar_renders.py: Workbench studio light, rotation and
skin colour; Cycles key/fill energy, direction and colour temperature), and inside it every render still
has its own head pose (yaw +-20, pitch +-10, roll +-5 degrees) and intensity (60-100% of the recipe).
Renders are cached as in avatar_renders.py; the landmarks and network outputs of a run are saved to
build/avatar_renders/sessions_<size>_seed<seed>.npz.

The product's own path does the rest: ``calibration.calibrate`` on the calibration renders (their neutral
renders averaged into the neutral reference, as the wizard and the ``calibrate`` command do), then the
``UserClassifier`` on held-out renders, features measured against that neutral: the head pose compensated,
the geometry and the network's probabilities (the default since 2026-12-21), or the geometry alone
(``--geometry-only``).
1. within a session: calibrate on the even renders, test on the odd ones (the target: >= 95% per user);
2. within a session, small head turns -> large ones (calibrate on |yaw| < 10, test on |yaw| >= 10);
3. across sessions: calibrate in one session, test in every other (another day, other lamps).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from avatar_renders import CACHE, SKIN, Renderer, add_render_arguments, studio_module
import figures
from common import one_thread, report


def sample_sessions(sessions: int, per_class: int, seed: int):
    """Render specifications (session, engine, label, intensity, pose, Light); engines alternate by session."""
    from emotional_avatar.expression import CLASSES

    studio = studio_module()
    rng = np.random.default_rng(1000 + seed)
    specs = []
    for session in range(sessions):
        engine = ("workbench", "cycles")[session % 2]
        if engine == "workbench":
            light = studio.Light(studio_light=studio.STUDIO_LIGHTS[int(rng.integers(len(studio.STUDIO_LIGHTS)))],
                                 studio_rotation=float(rng.uniform(-90, 90)), surface=SKIN[int(rng.integers(len(SKIN)))])
        else:
            light = studio.Light(key_energy=float(rng.uniform(0.4, 2.0)), key_azimuth=float(rng.uniform(-60, 60)),
                                 key_elevation=float(rng.uniform(-25, 25)), fill_energy=float(rng.uniform(0.4, 2.0)),
                                 kelvin=float(rng.uniform(2700, 7500)))
        for _ in range(per_class):
            for label in CLASSES:
                intensity = 0.0 if label == "neutral" else float(rng.uniform(0.6, 1.0))
                pose = (float(rng.uniform(-20, 20)), float(rng.uniform(-10, 10)), float(rng.uniform(-5, 5)))
                specs.append((session, engine, label, intensity, pose, light))
    return specs


def track(specs, size: int, samples: int):
    """(landmarks (n, 468, 3), network probabilities (n, 7), found (n,)) of every specified render."""
    from emotional_avatar.appearance import AppearanceModel
    from emotional_avatar.landmarks import FaceTracker

    render, tracker, appearance = Renderer(size, samples), FaceTracker(), AppearanceModel()
    marks = np.full((len(specs), 468, 3), np.nan)
    net = np.full((len(specs), 7), np.nan)
    found = np.zeros(len(specs), bool)
    start = time.perf_counter()
    try:
        for i, (_, engine, label, intensity, pose, light) in enumerate(specs):
            rgb, _ = render(engine, label, intensity, pose, light)
            result = tracker.process_image(rgb)
            if result.face_found:
                found[i], marks[i] = True, result.landmarks
                net[i] = appearance.read(rgb, result.landmarks).net_probabilities
    finally:
        render.close()
    print(f"{len(specs)} renders ({render.rendered} new, {render.seconds:.0f} s rendering, "
          f"{time.perf_counter() - start:.0f} s in all), {size}x{size}; face found in {found.sum()}")
    return marks, net, found


def calibrate_and_test(marks, net, labels, train, test, with_network=True):
    """Predicted labels of the ``test`` renders ("none" where no face) by a calibration on ``train``
    (``with_network``: the geometry and the network's probabilities, the product's default; False: the
    geometry alone)."""
    from emotional_avatar.expression import CLASSES
    from emotional_avatar.expression.calibration import calibrate
    from emotional_avatar.expression.features import measure_frames

    by_label = {c: marks[train & (labels == c)] for c in CLASSES}
    appearance = {c: net[train & (labels == c)] for c in CLASSES} if with_network else None
    classifier, _ = calibrate(by_label, appearance)
    out = np.full(test.sum(), "none", dtype=object)
    seen = ~np.isnan(net[test, 0])
    X, head_pose = measure_frames(marks[test][seen], classifier.neutral)
    network = net[test][seen] if with_network else None
    out[seen] = np.array(CLASSES)[classifier.predict_proba(X, network, head_pose).argmax(axis=1)]
    return out, classifier.C


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sessions", type=int, default=4, help="sessions (engines alternate, Workbench first)")
    parser.add_argument("--per-class", type=int, default=20, help="renders per class and session")
    add_render_arguments(parser)
    parser.add_argument("--geometry-only", action="store_true", help="calibrate as `calibrate --geometry-only`")
    args = parser.parse_args()
    args.with_network = not args.geometry_only

    one_thread()
    from emotional_avatar.expression import CLASSES

    specs = sample_sessions(args.sessions, args.per_class, args.seed)
    marks, net, found = track(specs, args.size, args.samples)
    session = np.array([s[0] for s in specs])
    labels = np.array([s[2] for s in specs])
    intensity = np.array([s[3] for s in specs])
    turn = np.abs(np.array([s[4][0] for s in specs]))
    order = np.zeros(len(specs), int)
    for s in range(args.sessions):
        order[session == s] = np.arange(np.sum(session == s))
    net[~found] = np.nan
    np.savez(CACHE / f"sessions_{args.size}_seed{args.seed}.npz", marks=marks, net=net, found=found, labels=labels,
             session=session, intensity=intensity, pose=np.array([s[4] for s in specs]))

    classes = list(CLASSES)
    for split, (first, second) in {"alternate renders": (order % 2 == 0, order % 2 == 1),
                                   "|yaw| < 10 -> |yaw| >= 10": (turn < 10, turn >= 10)}.items():
        truth, predicted, per_session = [], [], []
        for s in range(args.sessions):
            train, test = (session == s) & first & found, (session == s) & second
            out, C = calibrate_and_test(marks, net, labels, train, test, args.with_network)
            truth.append(labels[test]), predicted.append(out)
            per_session.append(f"session {s} ({specs[np.argmax(session == s)][1]}, C={C:g}): "
                               f"{np.mean(out == labels[test]):.3f}")
        truth, predicted = np.concatenate(truth), np.concatenate(predicted)
        balanced = report(f"per-user, within each session, {split} (all sessions pooled)", truth, predicted, classes)
        figures.value(f"seed{args.seed}_{'alternate' if split.startswith('alt') else 'small_to_large_turns'}"
                      f"{'' if args.with_network else '_geometry'}", balanced, "balanced accuracy",
                      f"per-user calibration on avatar renders, {args.sessions} sessions (one light each, pose +-20 deg, "
                      f"intensity 60-100%), seed {args.seed}, {split}, sessions pooled")
        print("  " + "; ".join(per_session))
        weak = np.concatenate([intensity[(session == s) & second] for s in range(args.sessions)])
        expr = truth != "neutral"
        print(f"  expressions at 60-80%: {np.mean(predicted[expr & (weak < 0.8)] == truth[expr & (weak < 0.8)]):.3f}; "
              f"at 80-100%: {np.mean(predicted[weak >= 0.8] == truth[weak >= 0.8]):.3f}")

    if args.sessions < 2:
        return 0                       # no other session to test a calibration in
    truth, predicted = [], []
    for a in range(args.sessions):
        for b in range(args.sessions):
            if a != b:
                out, _ = calibrate_and_test(marks, net, labels, (session == a) & found, session == b, args.with_network)
                truth.append(labels[session == b]), predicted.append(out)
    balanced = report("per-user, calibrated in one session, tested in each other one (all pairs pooled)",
                      np.concatenate(truth), np.concatenate(predicted), classes)
    figures.value(f"seed{args.seed}_across_sessions{'' if args.with_network else '_geometry'}", balanced,
                  "balanced accuracy", f"as seed{args.seed}_alternate, calibrated in one session and tested in "
                  "another (another light)")


if __name__ == "__main__":
    sys.exit(main())
