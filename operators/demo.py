"""The demo job: default avatar into a new .blend, saved, and a headless preview render."""

from __future__ import annotations

import time
from pathlib import Path

import bpy

from .jobs import default_scene
from .preview import add_camera_and_lights, configure_render, render_png


def run_demo(out_dir: Path, engine: str = "cycles", samples: int = 24, resolution=(640, 640),
             accessories: bool = True, log=print) -> tuple[Path, Path]:
    """Build the demo scene from scratch (default avatar, accessories, set-up), save ``avatar.blend``
    and render ``avatar.png``."""
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    head = default_scene(accessories)
    log(f"avatar set up ({time.perf_counter() - start:.1f} s): {len(head.children)} parts, "
        f"{len(head.data.shape_keys.key_blocks) - 1} shape keys")
    scene = bpy.context.scene
    add_camera_and_lights(scene, head)
    configure_render(scene, engine, resolution, samples)
    blend_path, png_path = out_dir / "avatar.blend", out_dir / "avatar.png"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend_path))
    log(f"saved {blend_path}")
    start = time.perf_counter()
    render_png(scene, str(png_path))
    log(f"rendered {png_path} ({engine}, {time.perf_counter() - start:.1f} s)")
    return blend_path, png_path
