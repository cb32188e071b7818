"""The main job: default avatar with accessories and templates, a real sample video baked onto it,
the .blend saved, a preview and a contact sheet rendered headless."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import bpy

from ..emotional_avatar.files import atomic_path
from .adapters.contact_sheet import render_contact_sheet
from .adapters.preview import add_camera_and_lights, configure_render, render_png
from .jobs import apply_default_templates, bake_onto, default_scene, save_blend


def run_demo(out_dir: Path, engine: str = "cycles", samples: int = 24, resolution=(640, 640),
             accessories: bool = True, templates: bool = True, video: Path | None = None,
             sheet_frames: int = 8, log=print, progress=None) -> dict:
    """The whole job; returns the paths written. ``video=None`` bakes nothing (preview only).

    ``log(text)`` gets one line per stage; ``progress(label, done, total)``, if given, follows the long ones.
    """
    progress = progress or (lambda label, done, total: None)
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    head = default_scene(accessories)
    if templates:
        apply_default_templates(head)
    parts = [c for c in head.children if c.type == 'MESH']         # eyes and accessories (not the head turn)
    log(f"avatar set up ({time.perf_counter() - start:.1f} s): {len(parts)} parts, "
        f"{len(head.data.shape_keys.key_blocks) - 1} shape keys{', templates' if templates else ''}")
    scene = bpy.context.scene
    report = None
    if video is not None:
        report = bake_onto(head, Path(video), log=log, progress=lambda done, total: progress("baking", done, total))
    add_camera_and_lights(scene, head)
    configure_render(scene, engine, resolution, samples)
    written = {"blend": out_dir / "avatar.blend", "preview": out_dir / "avatar.png"}
    save_blend(written["blend"], (video,), "demo .blend", backup=False)    # the demo's own folder, remade each run
    log(f"saved {written['blend']}")
    if report is not None:                         # preview at the baked frame that is happiest
        happiest = int(np.argmax(report.channel("EA happy")))
        fps = scene.render.fps / scene.render.fps_base
        scene.frame_set(int(round(scene.frame_start + report.times[happiest] * fps)))
    t = time.perf_counter()
    with atomic_path(written["preview"], what="preview") as temp:
        render_png(scene, str(temp))
    log(f"rendered {written['preview']} ({engine}, {samples} samples, {time.perf_counter() - t:.1f} s)")
    if report is not None and sheet_frames > 0:
        t = time.perf_counter()
        written["sheet"] = render_contact_sheet(
            scene, head, Path(video), report, out_dir / "contact_sheet.png", sheet_frames,
            progress=lambda done, total: progress("contact sheet", done, total))
        log(f"rendered {written['sheet']} ({sheet_frames} baked frames beside the video, "
            f"{time.perf_counter() - t:.1f} s)")
    return written
