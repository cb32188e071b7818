"""Render the neutral-to-emotion strip of the built-in templates on the default avatar (docs image):

    EMOTIONAL_AVATAR_DATA=... .venv/blender45/bin/python scripts/render_template_strip.py angry docs/templates_angry.png

Five tiles at 0, 25, 50, 75 and 100 % of the emotion's weight (Cycles CPU, small), faces cropped.
"""

import importlib
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

WEIGHTS = (0.0, 0.25, 0.5, 0.75, 1.0)


def main(argv) -> int:
    import cv2
    import numpy as np

    import bpy

    from emotional_avatar.cli.blender_layer import register_extension
    from emotional_avatar.templates import DEFAULT_FOR_EMOTION, builtin_template

    emotion = argv[0] if argv else "angry"
    out = Path(argv[1] if len(argv) > 1 else ROOT / "docs" / f"templates_{emotion}.png")
    package = register_extension().__name__
    avatar = importlib.import_module(f"{package}.operators.adapters.avatar")
    preview = importlib.import_module(f"{package}.operators.adapters.preview")
    templates = importlib.import_module(f"{package}.operators.adapters.template_graph")
    channels_module = importlib.import_module(f"{package}.operators.adapters.template_channels")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    head = avatar.add_default_avatar(scene.collection)
    report = templates.apply_templates(head, {emotion: builtin_template(DEFAULT_FOR_EMOTION[emotion])})
    preview.add_camera_and_lights(scene, head)
    preview.configure_render(scene, "cycles", (400, 400), 24)
    channels = channels_module.TemplateChannels(head)
    tiles = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for w in WEIGHTS:
            channels.set({f"EA {emotion}": w})
            path = f"{tmp}/tile.png"
            preview.render_png(scene, path)
            image = cv2.imread(path)
            tile = image[40:300, 70:330]                      # the face
            cv2.putText(tile, f"{int(round(100 * w))}%", (8, 250), cv2.FONT_HERSHEY_SIMPLEX, 0.55,
                        (235, 235, 235), 1, cv2.LINE_AA)
            tiles.append(tile)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), np.hstack(tiles))
    print(f"wrote {out}: align {report['align_seconds']:.2f} s, apply {report['seconds']:.2f} s, "
          f"renders {time.perf_counter() - t0:.1f} s; {report['templates'][emotion]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
