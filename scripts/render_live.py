"""Render the README's live-mode image (writes docs/live.png) with the project's bpy env:

    .venv/blender45/bin/python scripts/render_live.py [--video PATH] [--frames 330] [--engine workbench]

Live mode runs on a video (the modal operator driven by stand-in timer events, as in the tests) until
``--frames`` results were applied; then the avatar is rendered as it stands, and the render is put beside
the "EA Camera Preview" image (the camera frame with the landmarks and the recognised label).
"""

import argparse
import os
import sys
import time
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
SHARED = Path(os.environ.get("EMOTIONAL_AVATAR_SHARED", ROOT.parent / "shared")) / "data"


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--video", default=str(SHARED / "video" / "sad_to_happy_640x360.mp4"))
    parser.add_argument("--frames", type=int, default=330, help="live results before the picture (default 330)")
    parser.add_argument("--engine", default="workbench")
    parser.add_argument("--out", default=str(ROOT / "docs" / "live.png"))
    args = parser.parse_args()

    import cv2
    import numpy as np
    import bpy

    from emotional_avatar.cli.blender_layer import import_blender_module, register_extension

    register_extension()
    preview = import_blender_module("operators.adapters.preview")
    live = import_blender_module("operators.live")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.avatar.add_default_avatar()
    head = bpy.context.active_object
    bpy.ops.avatar.add_default_accessories()
    bpy.context.view_layer.objects.active = head
    bpy.ops.avatar.setup_avatar()
    scene = bpy.context.scene
    preview.add_camera_and_lights(scene, head)
    preview.configure_render(scene, args.engine, (360, 360), 24)
    settings = scene.emotional_avatar
    settings.source_kind, settings.video_path, settings.loop_video = 'VIDEO', args.video, False
    bpy.ops.avatar.live('EXEC_DEFAULT')
    run = live.active_run()
    timer = SimpleNamespace(type='TIMER', value='NOTHING')
    while run.applied < args.frames and run.operator.modal(bpy.context, timer) == {'PASS_THROUGH'}:
        time.sleep(live.TIMER_STEP)
    label = settings.live_label
    image = bpy.data.images[live.PREVIEW_IMAGE]
    w, h = image.size
    pixels = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(pixels)
    camera = (pixels.reshape(h, w, 4)[::-1, :, :3] * 255).astype(np.uint8)
    live.stop_live(restore=False)                 # keep the pose for the render
    tmp = Path(bpy.app.tempdir or "/tmp") / "ea_live_render.png"
    preview.render_png(scene, str(tmp))
    render = cv2.cvtColor(cv2.imread(str(tmp)), cv2.COLOR_BGR2RGB)
    camera = cv2.resize(camera, (int(camera.shape[1] * render.shape[0] / camera.shape[0]), render.shape[0]))
    out = np.hstack([camera, render])
    cv2.imwrite(args.out, cv2.cvtColor(out, cv2.COLOR_RGB2BGR))
    print(f"wrote {args.out}: frame {run.applied} results in, recognised '{label}'")
    return 0


if __name__ == "__main__":
    sys.exit(main())
