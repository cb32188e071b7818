"""Per-frame cost of the animation step inside Blender (the depsgraph included), and end-to-end bake speed.

    .venv/blender45/bin/python bench/animation_speed.py [--video PATH] [--repeats N] [--no-bake]

The default avatar with Add Default Accessories' defaults (topknot and eyebrows today), set up, in the
bpy module (one core when run by bench/run_all.py). The sample video is analyzed once; then, per frame
(median / p95), as a user's frame costs:
- driver.step: analysis result -> smoothed weights, detail coefficients, live handles, head rotation;
- apply: shape-key values, the live key (``u = B u_H``) through ``points.foreach_set`` on the face and
  every accessory, the head's pose and the templates' channels;
- depsgraph: ``depsgraph.update()`` after it, evaluating the face and every accessory (shape keys,
  drivers), which Blender does before each redraw;
- the whole frame: the three together.
And the bake of the 640x360 video (target >= 60 video frames per second), with its stage costs.
"""

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import figures  # noqa: E402


def stats(samples):
    ms = np.array(samples) * 1000
    return f"median {np.median(ms):.3f} ms, p95 {np.percentile(ms, 95):.3f} ms"


def avatar_with_accessories():
    """The default avatar, its default accessories and its set-up, in an empty scene; returns the head and them."""
    import bpy

    from emotional_avatar.animation.defaults import expression_library
    from emotional_avatar.cli.blender_layer import import_blender_module

    accessories = import_blender_module("operators.adapters.accessories")
    avatar_ops = import_blender_module("operators.adapters.avatar")
    rig_ops = import_blender_module("operators.adapters.rig_setup")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    head = avatar_ops.add_default_avatar(bpy.context.scene.collection)
    accessories.add_default_accessories(head)
    rig_ops.write_setup(head, *rig_ops.compute_setup(head, expression_library())[:4])
    print(f"avatar: {len(head.data.vertices)} face vertices, accessories "
          + ", ".join(f"{c.name} {len(c.data.vertices)}" for c in import_blender_module("operators.adapters.accessory_binding").accessories_of(head)))
    return head, import_blender_module("operators.adapters.accessory_binding").accessories_of(head)


def frame_times(live, analyses, repeats: int) -> dict:
    """Seconds of step, apply, depsgraph and the whole frame for every analyzed frame, ``repeats`` times."""
    import bpy

    depsgraph = bpy.context.evaluated_depsgraph_get()
    times = {k: [] for k in ("step", "apply", "depsgraph", "frame")}
    for _ in range(repeats):
        for analysis in analyses:
            a = time.perf_counter()
            frame = live.driver.step(analysis)
            b = time.perf_counter()
            live.apply(frame)
            c = time.perf_counter()
            depsgraph.update()
            d = time.perf_counter()
            for k, v in zip(times, (b - a, c - b, d - c, d - a)):
                times[k].append(v)
    return times


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--video", default=str(ROOT.parent / "shared/data/video/sad_to_happy_640x360.mp4"))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-bake", action="store_true")
    args = parser.parse_args()

    import cv2

    from emotional_avatar.animation.driver import DriveSettings
    from emotional_avatar.animation.pipeline import analyze_stream
    from emotional_avatar.capture import open_source
    from emotional_avatar.cli.blender_layer import import_blender_module, register_extension
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    cv2.setNumThreads(1)
    register_extension()
    drive = import_blender_module("operators.adapters.live_avatar")
    head, accessories = avatar_with_accessories()
    analyzer = ExpressionAnalyzer()
    analyses = [a for _, a in analyze_stream(open_source(args.video), analyzer)]
    live = drive.LiveAvatar(head, DriveSettings(mirror_mix=0.5))
    live.driver.set_user_neutral(analyzer.neutral.landmarks)
    times = frame_times(live, analyses, args.repeats)
    worn = (f"default avatar ({len(head.data.vertices)} vertices) + {len(accessories)} accessories "
            f"({', '.join(c.name for c in accessories)}: {sum(len(c.data.vertices) for c in accessories)} vertices)")
    what = (f"{worn}, mirror mix 0.5, the 472 analyzed frames "
            f"of the sample x {args.repeats}, bpy {__import__('bpy').app.version_string} module")
    for key, label in (("step", "driver.step (weights, detail, live handles, head rotation)"),
                       ("apply", "apply: key values, live key on face and accessories, pose, templates"),
                       ("depsgraph", "depsgraph.update() evaluating the face and every accessory"),
                       ("frame", "the whole frame: step + apply + depsgraph")):
        print(f"{label:<80} {stats(times[key])}")
        figures.samples(f"{key}_ms", np.array(times[key]) * 1e3, "ms", f"{label}; {what}")
    if not args.no_bake:
        bake(drive, head, args.video, worn)
    sys.stdout.flush()
    os._exit(0)                          # the bpy module may hang in its static destructors at exit


def bake(drive, head, video: str, accessories: str) -> None:
    """The synchronous bake of the video, mirror 0 and 0.5: frames per second, stages."""
    import bpy

    from emotional_avatar.animation.driver import DriveSettings
    from emotional_avatar.capture import open_source
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    for mirror in (0.0, 0.5):
        bpy.context.scene.render.fps = 24
        report = drive.bake_video(head, open_source(video), ExpressionAnalyzer(), DriveSettings(mirror_mix=mirror))
        stages = ", ".join(f"{k} {v:.2f} s" for k, v in report.stage_seconds.items())
        print(f"bake (mirror {mirror}): {report.frames} frames in {report.seconds:.2f} s = {report.fps:.0f} "
              f"frames/s (target >= 60); {stages}")
        figures.value(f"bake_fps_mirror{mirror:g}", report.fps, "frames/s", f"synchronous bake of the 640x360 sample "
                      f"({report.frames} frames), uncalibrated, mirror mix {mirror:g}: decode, analysis, driver, "
                      f"keyframes written; {accessories}")


if __name__ == "__main__":
    sys.exit(main())
