"""Does the baked avatar show what the person showed? Issue 14's transfer measure, frame by frame.

Run with the project's bpy environment from the project root:

    .venv/blender45/bin/python bench/bake_transfer.py [--frames 24] [--engine cycles] [--size 512] [--no-head-turn]
        [--templates] [--out build/bake_transfer]

For each sample video in ../shared/data/video: the product's bake path (``operators/jobs.py``: the default
avatar with its default accessories, set up, ``bake_onto`` with the default settings (the head turn on
unless ``--no-head-turn``; the camera faces the avatar's rest pose)), then ``--frames`` frames spread over the
clip. Each is judged twice by the project's person-independent network (``NetworkClassifier``: face-api.js's FaceExpressionNet, five classes):
on the person's video frame and on a frontal render of the baked avatar at that frame. Printed per video:
how often the two classes agree, against the agreement of always answering the person's most common class,
and the person's and the avatar's class per frame. Templates are off unless ``--templates`` (paint is for
people, and the network was not made to read kumadori). A contact sheet goes to ``--out``.

Run by ``bench/run_all.py --only bake_transfer`` it hands its figures over (bench/figures.py), per video
(``smile_neutral``, ``sad_to_happy``): ``{video}_agree``, ``{video}_judged`` (frames with the person's face
found), ``{video}_majority`` (the agreement of always answering the person's commonest class),
``{video}_video_frames`` (the clip's length); and ``all_agree`` / ``all_judged`` / ``all_majority``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import figures  # noqa: E402
from common import segment_labels  # noqa: E402

VIDEOS = ("smile_neutral_640x360.mp4", "sad_to_happy_640x360.mp4")


def person_frames(video: Path, indices) -> list:
    """The person's RGB frames at the given frame indices."""
    import cv2

    capture = cv2.VideoCapture(str(video))
    frames, wanted, i = [], set(indices), 0
    while True:
        ok, bgr = capture.read()
        if not ok:
            break
        if i in wanted:
            frames.append(bgr[:, :, ::-1].copy())
        i += 1
    capture.release()
    return frames


def frame_count(video: Path) -> int:
    import cv2

    capture = cv2.VideoCapture(str(video))
    n = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    capture.release()
    return n


def avatar_renders(obj, indices, frame_start, engine, size, out: Path):
    """(renders RGB, eye counts) of the baked avatar at the given frames: a frontal render each, and each eye's
    iris and sclera pixels from a mask pass of the same frame (``operators/eye_check.py``)."""
    import bpy
    import cv2
    from emotional_avatar.cli.blender_layer import import_blender_module

    preview = import_blender_module("operators.adapters.preview")
    eye_check = import_blender_module("operators.adapters.eye_check")
    scene = bpy.context.scene
    if scene.camera is None:
        preview.add_camera_and_lights(scene, obj)
    preview.configure_render(scene, engine, (size, size), 16)
    renders, eyes = [], []
    for i in indices:
        scene.frame_set(frame_start + i)
        path = out / f"avatar_{i:04d}.png"
        scene.render.filepath = str(path)
        bpy.ops.render.render(write_still=True)
        rgb = cv2.imread(str(path))[:, :, ::-1].copy()
        renders.append(rgb)
        eyes.append(eye_check.count_eye_pixels(scene, obj, beauty=rgb))
    return renders, eyes


def network_classes(images, tracker, net) -> list:
    """The project's network's class of each image's face (a fresh detection each), None without a face."""
    classes = []
    for rgb in images:
        tracker.reset()
        found = tracker.process_image(rgb)
        classes.append(int(np.argmax(net.read(rgb, found.landmarks).probabilities)) if found.face_found else None)
    return classes


def eye_faults(eyes, blinks) -> tuple[int, int, int]:
    """(eyes checked, open eyes without a drawn iris, eyes baked shut (blink >= 0.9) that show the eyeball)."""
    checked = no_iris = not_shut = 0
    for frame_eyes, frame_blinks in zip(eyes, blinks):
        for eye, blink in zip(frame_eyes, frame_blinks):
            checked += 1
            if blink >= 0.9:
                not_shut += not eye.is_closed
            elif not eye.is_closed and not (eye.is_open and eye.iris_drawn):
                no_iris += 1
    return checked, no_iris, not_shut


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--engine", default="cycles")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--templates", action="store_true")
    parser.add_argument("--no-head-turn", dest="head_turn", action="store_false",
                        help="bake without the head turn (the render is frontal either way: the camera faces the "
                             "avatar's rest pose)")
    parser.add_argument("--judge", choices=("network", "fer", "both"), default="both",
                        help="who judges person and avatar: the project's network, an independent one (fer), or both")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "bake_transfer")
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared")
    args = parser.parse_args(argv)

    import cv2
    from emotional_avatar.animation.driver import DriveSettings
    from emotional_avatar.animation.patterns import BLINK_KEYS
    from emotional_avatar.appearance.model import AppearanceModel
    from emotional_avatar.cli.blender_layer import import_blender_module, register_extension
    from emotional_avatar.landmarks import FaceTracker

    register_extension()
    jobs = import_blender_module("operators.jobs")
    tracker, net = FaceTracker(), AppearanceModel()
    judges = {"network": lambda images: network_classes(images, tracker, net)}
    if args.judge in ("fer", "both"):
        from fer_judge import FerJudge

        fer = FerJudge()
        judges["fer"] = lambda images: [None if p is None else int(np.argmax(p)) for p in map(fer.classes, images)]
    if args.judge == "fer":
        del judges["network"]
    totals = {name: [0, 0, 0] for name in judges}          # agree, judged, majority
    eye_totals = [0, 0, 0]
    for name in VIDEOS:
        video = args.shared / "data" / "video" / name
        if not video.exists():
            raise SystemExit(f"missing sample video {video}: ../shared must be beside the checkout")
        out = args.out / video.stem
        out.mkdir(parents=True, exist_ok=True)
        frames = frame_count(video)
        indices = np.linspace(0, frames - 1, args.frames).round().astype(int).tolist()
        obj = jobs.default_scene(accessories=True)
        if args.templates:
            jobs.apply_default_templates(obj)
        report = jobs.bake_onto(obj, video, settings=DriveSettings(head_rotation=args.head_turn), log=lambda *a: None)
        people = person_frames(video, indices)
        renders, eyes = avatar_renders(obj, indices, 1, args.engine, args.size, out)
        short = video.stem.removesuffix("_640x360")
        what = (f"{video.name} ({frames} frames), {args.frames} frames spread over it: the default bake (operators/"
                "jobs.py: the default avatar and accessories, set up, default settings, the head turn "
                f"{'on' if args.head_turn else 'off'}, templates {'on' if args.templates else 'off'}), the person's "
                f"frame and a frontal {args.engine} render of the baked avatar at {args.size} px each judged by")
        print(f"{video.name}:")
        labels, occluded = segment_labels(video.name)
        for judge, classify in judges.items():
            result = agreement(classify(people), classify(renders), indices, labels, occluded, judge)
            totals[judge] = [t + result[k] for t, k in zip(totals[judge], ("agree", "judged", "majority"))]
            record(short, judge, result, f"{what} {JUDGES[judge]}", frames)
        blinks = [[report.values[i].get(BLINK_KEYS[side], 0.0) for side in ("left", "right")] for i in indices]
        checked, no_iris, not_shut = eye_faults(eyes, blinks)
        eye_totals = [t + v for t, v in zip(eye_totals, (checked, no_iris, not_shut))]
        print(f"  eyes ({args.engine} mask pass): {checked} eyes checked, {no_iris} open without an iris drawn, "
              f"{not_shut} baked shut (blink >= 0.9) showing the eyeball; "
              f"{sum(b >= 0.9 for f in blinks for b in f)} baked shut")
        figures.value(f"{short}_eyes_no_iris", no_iris, "eyes", f"of {checked} eyes (both eyes of each frame), open "
                      f"eyes whose iris the render does not show, {what} the eye mask pass (operators/eye_check.py)")
        figures.value(f"{short}_eyes_not_shut", not_shut, "eyes", f"of {checked} eyes, eyes baked shut (blink >= "
                      f"0.9) that show the eyeball, {what} the eye mask pass")
        sheet = [np.hstack([cv2.resize(p, (int(p.shape[1] * 256 / p.shape[0]), 256)), cv2.resize(r, (256, 256))])
                 for p, r in zip(people, renders)][::max(1, args.frames // 6)]
        cv2.imwrite(str(out / "sheet.png"), np.vstack(sheet)[:, :, ::-1])
    both = (f"both sample videos, {args.frames} frames each, the default bake with the head turn "
            f"{'on' if args.head_turn else 'off'}, {args.engine} {args.size} px, templates "
            f"{'on' if args.templates else 'off'}")
    for judge, (agree, judged, majority) in totals.items():
        prefix = "all" if judge == "network" else f"all_{judge}"
        figures.value(f"{prefix}_agree", agree, "frames", f"frames whose two classes agree, {both}; {JUDGES[judge]}")
        figures.value(f"{prefix}_judged", judged, "frames", f"frames with the person's face found, {both}")
        figures.value(f"{prefix}_majority", majority, "frames", f"frames where the person's commonest class agrees, "
                      f"{both}; {JUDGES[judge]}")
        print(f"all videos, {judge}: {agree}/{judged} = {agree / max(judged, 1):.2f} agree (the majority-class "
              f"answer: {majority / max(judged, 1):.2f}); engine {args.engine}, {args.size} px")
    print(f"eyes: {eye_totals[0]} checked, {eye_totals[1]} open without an iris, {eye_totals[2]} shut showing the "
          "eyeball")
    return 0


JUDGES = {"network": "the project's network (FaceExpressionNet, five classes)",
          "fer": "an independent judge (bench/fer_judge.py: fer's mini-Xception with its own Haar face detector)"}


def agreement(person, avatar, indices, labels, occluded, judge: str) -> dict:
    """Print and return how often the avatar's class is the person's (all frames, unoccluded ones) and the label's."""
    from emotional_avatar.expression import CLASSES

    judged = [(p, a) for p, a in zip(person, avatar) if p is not None]
    agree = sum(p == a for p, a in judged)
    common = max(set(p for p, _ in judged), key=[p for p, _ in judged].count) if judged else None
    majority = sum(p == common for p, _ in judged)
    seen = [(p, a) for (p, a), i in zip(zip(person, avatar), indices) if p is not None and not occluded[i]]
    truth = [labels[i] for i in indices]
    labelled = [(t, a) for t, a in zip(truth, avatar) if t != "transition"]
    print(f"  {judge}: the avatar's class agrees with the person's on {agree}/{len(judged)} frames "
          f"= {agree / max(len(judged), 1):.2f} (always '{CLASSES[common] if judged else '-'}': {majority}/{len(judged)})")
    print("    person: " + " ".join(CLASSES[c][:3] if c is not None else "---" for c in person))
    print("    avatar: " + " ".join(CLASSES[c][:3] if c is not None else "---" for c in avatar))
    print("    label:  " + " ".join(t[:3] if t != "transition" else "(tr" for t in truth)
          + "  (bench/labels: a person's reading of the clip)")
    result = {"agree": agree, "judged": len(judged), "majority": majority,
              "seen_agree": sum(p == a for p, a in seen), "seen": len(seen),
              "label_agree": sum(a is not None and CLASSES[a] == t for t, a in labelled), "labelled": len(labelled)}
    print(f"    with the face unoccluded (bench/labels): {result['seen_agree']}/{result['seen']} agree; the avatar's "
          f"class against the labels (transitions left out): {result['label_agree']}/{result['labelled']}")
    return result


def record(short: str, judge: str, result: dict, what: str, frames: int) -> None:
    """The figures of one video and judge (the network's keep their names: ``{video}_agree``...)."""
    key = short if judge == "network" else f"{short}_{judge}"
    figures.value(f"{key}_agree", result["agree"], "frames", f"frames whose two classes agree, {what}")
    figures.value(f"{key}_judged", result["judged"], "frames", f"frames with the person's face found, {what}")
    figures.value(f"{key}_majority", result["majority"], "frames", f"frames where always answering the person's "
                  f"commonest class agrees, {what}")
    figures.value(f"{key}_agree_unoccluded", result["seen_agree"], "frames", f"of {result['seen']} frames whose "
                  f"person's face is unoccluded (bench/labels), frames whose two classes agree, {what}")
    figures.value(f"{key}_avatar_vs_labels", result["label_agree"], "frames", f"of {result['labelled']} labelled "
                  f"frames (transitions left out), frames where the avatar's class is the label's, {what}")
    if judge == "network":
        figures.value(f"{short}_video_frames", frames, "frames", "frames in the video")


if __name__ == "__main__":
    sys.exit(main())
