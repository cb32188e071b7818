"""Per-frame cost of the animation step inside Blender, and end-to-end bake speed.

    OMP_NUM_THREADS=1 .venv/blender45/bin/python bench/animation_speed.py [--video PATH] [--repeats N]

Default avatar with two accessories (beard, topknot), set up. Prints, per frame (median / p95):
- driver.step: analysis result -> smoothed weights, detail coefficients, live handles, head rotation
- apply: shape-key values + the live key through ``points.foreach_set`` on face and accessories
- step + apply together (the issue's target: <= 3 ms)
and the bake of a 640x360 video (target >= 60 video frames per second), with its stage costs.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def stats(samples):
    ms = np.array(samples) * 1000
    return f"median {np.median(ms):.3f} ms, p95 {np.percentile(ms, 95):.3f} ms"


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--video", default=str(ROOT.parent / "shared/data/video/sad_to_happy_640x360.mp4"))
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    import cv2
    import bpy

    from emotional_avatar.animation.driver import DriveSettings
    from emotional_avatar.animation.pipeline import analyze_stream
    from emotional_avatar.capture import open_source
    from emotional_avatar.cli.blender_layer import import_blender_module, register_extension
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    cv2.setNumThreads(1)
    register_extension()
    accessories = import_blender_module("operators.accessories")
    avatar_ops = import_blender_module("operators.avatar")
    rig_ops = import_blender_module("operators.rig")
    drive = import_blender_module("operators.drive")
    from emotional_avatar.animation.defaults import expression_library

    bpy.ops.wm.read_factory_settings(use_empty=True)
    head = avatar_ops.add_default_avatar(bpy.context.scene.collection)
    accessories.add_default_accessories(head, ("beard", "topknot"))
    t0 = time.perf_counter()
    library = expression_library()
    rig_ops.write_setup(head, *rig_ops.compute_setup(head, library))
    print(f"avatar: {len(head.data.vertices)} face vertices, accessories "
          + ", ".join(f"{c.name} {len(c.data.vertices)}" for c in accessories.accessories_of(head))
          + f"; set-up {time.perf_counter() - t0:.2f} s (render, detect, raycast, basis, keys)")

    analyzer = ExpressionAnalyzer()
    analyses = [a for _, a in analyze_stream(open_source(args.video), analyzer)]
    live = drive.LiveAvatar(head, DriveSettings(mirror_mix=0.5))
    live.driver.set_user_neutral(analyzer.neutral.landmarks)
    step_t, apply_t, both_t = [], [], []
    for _ in range(args.repeats):
        for analysis in analyses:
            a = time.perf_counter()
            frame = live.driver.step(analysis)
            b = time.perf_counter()
            live.apply(frame)
            c = time.perf_counter()
            step_t.append(b - a)
            apply_t.append(c - b)
            both_t.append(c - a)
    print(f"driver.step            {stats(step_t)}")
    print(f"apply (face + 2 acc.)  {stats(apply_t)}")
    print(f"step + apply           {stats(both_t)}   (target <= 3 ms)")

    for mirror in (0.0, 0.5):
        bpy.context.scene.render.fps = 24
        report = drive.bake_video(head, open_source(args.video), ExpressionAnalyzer(), DriveSettings(mirror_mix=mirror))
        stages = ", ".join(f"{k} {v:.2f} s" for k, v in report.stage_seconds.items())
        print(f"bake (mirror {mirror}): {report.frames} frames in {report.seconds:.2f} s = {report.fps:.0f} "
              f"frames/s (target >= 60); {stages}")
    t = time.perf_counter()
    n = sum(1 for _ in iter(open_source(args.video).read, None))
    decode = time.perf_counter() - t
    print(f"decode alone: {n} frames in {decode:.2f} s ({n / decode:.0f} frames/s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
