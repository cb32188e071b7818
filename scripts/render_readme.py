"""Render the README images (run with the project's bpy env; writes docs/*.png):

    .venv/blender45/bin/python scripts/render_readme.py [--engine cycles] [--size 320]

docs/expressions.png: the default avatar with its default accessories, set up, at neutral and at each
expression's shape key ("EA happy", ...), side by side. docs/avatar.png: the same avatar at neutral,
larger (``--hero-size``).
"""

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--engine", default="cycles")
    parser.add_argument("--size", type=int, default=320)
    parser.add_argument("--samples", type=int, default=24)
    parser.add_argument("--hero-size", type=int, default=640)
    args = parser.parse_args()

    import cv2
    import numpy as np
    import bpy

    from emotional_avatar.cli.blender_layer import import_blender_module, register_extension

    register_extension()
    preview = import_blender_module("operators.adapters.preview")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.avatar.add_default_avatar()
    head = bpy.context.active_object
    bpy.ops.avatar.add_default_accessories()
    bpy.ops.avatar.setup_avatar()
    scene = bpy.context.scene
    preview.add_camera_and_lights(scene, head)
    preview.configure_render(scene, args.engine, (args.size, args.size), args.samples)
    tiles = []
    objects = [head] + [c for c in head.children if c.type == 'MESH' and c.data.shape_keys]
    for expression in ("neutral", "happy", "angry", "surprised", "sad"):
        for obj in objects:
            for key in obj.data.shape_keys.key_blocks:
                if key.name.startswith("EA "):
                    key.value = 1.0 if key.name == f"EA {expression}" else 0.0
        path = ROOT / "build" / "readme" / f"{expression}.png"
        preview.render_png(scene, str(path))
        tile = cv2.imread(str(path))
        cv2.putText(tile, expression, (10, args.size - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (235, 235, 235), 2)
        tiles.append(tile)
    out = ROOT / "docs" / "expressions.png"
    cv2.imwrite(str(out), np.hstack(tiles))
    print(f"wrote {out}")
    for obj in objects:                                        # back to neutral for the large picture
        for key in obj.data.shape_keys.key_blocks:
            if key.name.startswith("EA "):
                key.value = 0.0
    preview.configure_render(scene, args.engine, (args.hero_size, args.hero_size), args.samples)
    hero = ROOT / "docs" / "avatar.png"
    preview.render_png(scene, str(hero))
    print(f"wrote {hero}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
