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


def person_classes(video: Path, indices, tracker, net):
    """(frames RGB, classes or None) of the person at the given frame indices."""
    import cv2

    capture = cv2.VideoCapture(str(video))
    frames, classes, wanted, i = [], [], set(indices), 0
    while True:
        ok, bgr = capture.read()
        if not ok:
            break
        if i in wanted:
            rgb = bgr[:, :, ::-1].copy()
            tracker.reset()
            found = tracker.process_image(rgb)
            frames.append(rgb)
            classes.append(int(np.argmax(net.read(rgb, found.landmarks).probabilities)) if found.face_found else None)
        i += 1
    capture.release()
    return frames, classes


def frame_count(video: Path) -> int:
    import cv2

    capture = cv2.VideoCapture(str(video))
    n = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    capture.release()
    return n


def avatar_classes(obj, indices, frame_start, engine, size, out: Path, tracker, net):
    import bpy
    import cv2
    from emotional_avatar.cli.blender_layer import import_blender_module

    preview = import_blender_module("operators.adapters.preview")
    scene = bpy.context.scene
    if scene.camera is None:
        preview.add_camera_and_lights(scene, obj)
    preview.configure_render(scene, engine, (size, size), 16)
    renders, classes = [], []
    for i in indices:
        scene.frame_set(frame_start + i)
        path = out / f"avatar_{i:04d}.png"
        scene.render.filepath = str(path)
        bpy.ops.render.render(write_still=True)
        rgb = cv2.imread(str(path))[:, :, ::-1].copy()
        tracker.reset()
        found = tracker.process_image(rgb)
        renders.append(rgb)
        classes.append(int(np.argmax(net.read(rgb, found.landmarks).probabilities)) if found.face_found else None)
    return renders, classes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--engine", default="cycles")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--templates", action="store_true")
    parser.add_argument("--no-head-turn", dest="head_turn", action="store_false",
                        help="bake without the head turn (the render is frontal either way: the camera faces the "
                             "avatar's rest pose)")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "bake_transfer")
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared")
    args = parser.parse_args(argv)

    import cv2
    from emotional_avatar.animation.driver import DriveSettings
    from emotional_avatar.appearance.model import AppearanceModel
    from emotional_avatar.cli.blender_layer import import_blender_module, register_extension
    from emotional_avatar.expression import CLASSES
    from emotional_avatar.landmarks import FaceTracker

    register_extension()
    jobs = import_blender_module("operators.jobs")
    tracker, net = FaceTracker(), AppearanceModel()
    total_agree = total_base = total_n = 0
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
        jobs.bake_onto(obj, video, settings=DriveSettings(head_rotation=args.head_turn), log=lambda *a: None)
        people, person = person_classes(video, indices, tracker, net)
        renders, avatar = avatar_classes(obj, indices, 1, args.engine, args.size, out, tracker, net)
        judged = [(p, a) for p, a in zip(person, avatar) if p is not None]
        agree = sum(p == a for p, a in judged)
        common = max(set(p for p, _ in judged), key=[p for p, _ in judged].count)
        base = sum(p == common for p, _ in judged)
        total_agree, total_base, total_n = total_agree + agree, total_base + base, total_n + len(judged)
        print(f"{video.name}: the avatar's class agrees with the person's on {agree}/{len(judged)} frames "
              f"= {agree / max(len(judged), 1):.2f} (always '{CLASSES[common]}': {base}/{len(judged)})")
        print("  person: " + " ".join(CLASSES[c][:3] if c is not None else "---" for c in person))
        print("  avatar: " + " ".join(CLASSES[c][:3] if c is not None else "---" for c in avatar))
        labels, occluded = segment_labels(video.name)
        truth = [labels[i] for i in indices]
        print("  label:  " + " ".join(t[:3] if t != "transition" else "(tr" for t in truth)
              + "  (bench/labels: a person's reading of the clip)")
        seen = [(p, a) for (p, a), i in zip(zip(person, avatar), indices) if p is not None and not occluded[i]]
        seen_agree = sum(p == a for p, a in seen)
        labelled = [(t, a) for t, a in zip(truth, avatar) if t != "transition"]
        label_agree = sum(a is not None and CLASSES[a] == t for t, a in labelled)
        print(f"  with the face unoccluded (bench/labels): {seen_agree}/{len(seen)} agree; the avatar's class "
              f"against the labels (transitions left out): {label_agree}/{len(labelled)}")
        short = video.stem.removesuffix("_640x360")
        what = (f"{video.name} ({frames} frames), {args.frames} frames spread over it: the default bake (operators/"
                "jobs.py: the default avatar and accessories, set up, default settings, the head turn "
                f"{'on' if args.head_turn else 'off'}, "
                f"templates {'on' if args.templates else 'off'}), the person's frame and a frontal {args.engine} "
                f"render of the baked avatar at {args.size} px each judged by the project's network "
                "(FaceExpressionNet, five classes)")
        figures.value(f"{short}_agree", agree, "frames", f"frames whose two classes agree, {what}")
        figures.value(f"{short}_judged", len(judged), "frames", f"frames with the person's face found, {what}")
        figures.value(f"{short}_majority", base, "frames", f"frames where always answering the person's commonest "
                      f"class ('{CLASSES[common]}') agrees, {what}")
        figures.value(f"{short}_video_frames", frames, "frames", f"frames in {video.name}")
        figures.value(f"{short}_agree_unoccluded", seen_agree, "frames", f"of {len(seen)} frames whose person's face "
                      f"is unoccluded (bench/labels), frames whose two classes agree, {what}")
        figures.value(f"{short}_avatar_vs_labels", label_agree, "frames", f"of {len(labelled)} labelled frames "
                      f"(transitions left out), frames where the avatar's class is the label's, {what}")
        sheet = [np.hstack([cv2.resize(p, (int(p.shape[1] * 256 / p.shape[0]), 256)), cv2.resize(r, (256, 256))])
                 for p, r in zip(people, renders)][::max(1, args.frames // 6)]
        cv2.imwrite(str(out / "sheet.png"), np.vstack(sheet)[:, :, ::-1])
    both = (f"both sample videos, {args.frames} frames each, the default bake with the head turn "
            f"{'on' if args.head_turn else 'off'}, {args.engine} "
            f"{args.size} px, templates {'on' if args.templates else 'off'}; the network judges person and avatar")
    figures.value("all_agree", total_agree, "frames", f"frames whose two classes agree, {both}")
    figures.value("all_judged", total_n, "frames", f"frames with the person's face found, {both}")
    figures.value("all_majority", total_base, "frames", f"frames where the person's commonest class agrees, {both}")
    print(f"all videos: {total_agree}/{total_n} = {total_agree / max(total_n, 1):.2f} agree "
          f"(the majority-class answer: {total_base / max(total_n, 1):.2f}); engine {args.engine}, {args.size} px, "
          f"templates {'on' if args.templates else 'off'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
