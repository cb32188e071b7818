"""Figures for the emotional templates:

    EMOTIONAL_AVATAR_DATA=... .venv/blender45/bin/python bench/templates.py [--no-render]

Alignment time; where the feature points land (dot template, centroid vs handle UV, output px);
leave-one-out error of the warp; per-vertex agreement of one template on two different unwraps (core
only). Then, in the bpy module, headless Cycles renders of the kumadori on the default avatar and on a
copy unwrapped cylindrically: the IoU of the pixels the paint changes (as
``tests/blender/test_templates_blender.py`` renders them; ``--no-render`` skips this part).
Each printed figure is also handed to run_all (``bench/figures.py``): the accuracies are deterministic,
the seconds are one unpinned run's wall time.
"""

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests"), str(ROOT / "tests" / "core")]
sys.path.insert(0, str(ROOT / "bench"))

import figures  # noqa: E402

LAYOUTS = {"makehuman": "the default head (MakeHuman UVs)", "cylindrical": "the default head unwrapped "
           "cylindrically", "reshaped": "a reshaped head (wider brow, shallower, cylindrical UVs)"}


def slug(name: str) -> str:
    return name.replace(" ", "_")


def cycles_iou() -> tuple[float, int, int]:
    """Kumadori rendered by Cycles (200x200, 8 samples, seed 7, no denoising) on the default avatar and on its
    cylindrically unwrapped copy, each at anger 0 and 1: (IoU of the changed pixels, pixels on each)."""
    import importlib
    import tempfile

    import bpy

    from emotional_avatar.cli.blender_layer import register_extension
    from emotional_avatar.templates import builtin_template
    from templatedata import cylindrical_uvs

    ext = register_extension()
    ops = lambda name: importlib.import_module(f"{ext.__name__}.operators.{name}")   # noqa: E731
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    head = ops("avatar").add_default_avatar(scene.collection)
    other = head.copy()
    other.data = head.data.copy()
    other.data.materials[0] = head.data.materials[0].copy()
    scene.collection.objects.link(other)
    mesh = ops("adapters.meshes").polymesh_from_mesh(other.data)
    layer = other.data.uv_layers.new(name="Cylinder")
    layer.data.foreach_set("uv", cylindrical_uvs(mesh.vertices, mesh.corner_verts, mesh.loop_starts,
                                                 mesh.loop_totals).astype(np.float32).ravel())
    other.data.uv_layers.active = layer
    layer.active_render = True
    for obj in (head, other):
        ops("adapters.template_graph").apply_templates(obj, {"angry": builtin_template("kumadori")})
    preview = ops("adapters.preview")
    preview.add_camera_and_lights(scene, head)
    preview.configure_render(scene, "cycles", (200, 200), 8)
    scene.cycles.use_denoising = False
    scene.cycles.seed = 7
    masks = []
    with tempfile.TemporaryDirectory() as tmp:
        def render(name):
            import cv2

            path = str(Path(tmp) / f"{name}.png")
            preview.render_png(scene, path)
            return cv2.imread(path).astype(np.float64)

        for shown in (head, other):
            for obj in (head, other):
                obj.hide_render = obj is not shown
            channels = ops("adapters.template_channels").TemplateChannels(shown)
            channels.set({"EA angry": 0.0})
            base = render("base")
            channels.set({"EA angry": 1.0})
            masks.append(np.abs(render("painted") - base).sum(axis=2) > 40)
    a, b = masks
    return float((a & b).sum() / (a | b).sum()), int(a.sum()), int(b.sum())


def main() -> int:
    import argparse

    import cv2

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-render", action="store_true", help="skip the Cycles renders (no bpy needed)")
    args = parser.parse_args()

    from emotional_avatar.avatar import load_default_avatar
    from emotional_avatar.templates import BUILTIN_DRAWINGS, align_template, builtin_template
    from emotional_avatar.templates.avatar import default_handle_vertices
    from emotional_avatar.templates.builtin import FEATURE_LANDMARKS
    from templatedata import cylindrical_copy, reshaped_copy
    from test_templates import _agreement, _dots_template

    head = load_default_avatar().head
    handles = default_handle_vertices(head.n_vertices)
    layouts = {"makehuman": head, "cylindrical": cylindrical_copy(head), "reshaped": reshaped_copy(head)}
    for name in BUILTIN_DRAWINGS:
        t0 = time.perf_counter()
        builtin_template(name)
        seconds = time.perf_counter() - t0
        print(f"draw {name:10s} {seconds:.2f} s")
        figures.value(f"draw_{slug(name)}_s", seconds, "s", f"drawing the built-in {name} template by code, wall "
                      "time of one call, not pinned")
    for layout, mesh in layouts.items():
        times = [align_template(builtin_template(n), mesh, handles).report["seconds"] for n in BUILTIN_DRAWINGS]
        aligned = align_template(_dots_template(), mesh, handles, holdout=True)
        r = aligned.report
        n, labels, stats, centroids = cv2.connectedComponentsWithStats((aligned.image[..., 3] > 128).astype(np.uint8))
        errors = []
        for lm in FEATURE_LANDMARKS:
            if lm not in aligned.points:
                continue
            x, y = aligned.points[lm].astype(int)
            around = labels[max(y - 2, 0):y + 3, max(x - 2, 0):x + 3]
            label = np.bincount(around[around > 0]).argmax() if around.max() else 0
            if label and stats[label, 4] < 2000:
                errors.append(np.linalg.norm(centroids[label] + 0.5 - aligned.points[lm]))
        errors = np.array(errors)
        on = LAYOUTS[layout]
        figures.value(f"{layout}_align_s", np.mean(times), "s", f"align_template on {on}: mean wall time per "
                      f"built-in template ({len(times)}), from the report's seconds; one run, not pinned")
        figures.value(f"{layout}_dot_median_px", np.median(errors), "px", f"{on}: dots drawn on the template's "
                      "feature points, aligned with the handles held out: median distance of each dot's blob "
                      "centroid from where its handle's UV lands (output texture px)")
        figures.value(f"{layout}_dot_p90_px", np.percentile(errors, 90), "px", f"{on}: as dot_median_px, the "
                      "90th percentile")
        figures.value(f"{layout}_dots", len(errors), "dots", f"{on}: dots measured (blob found under the point)")
        figures.value(f"{layout}_holdout_mean_px", r["holdout_px_mean"], "px", f"{on}: leave-one-out error of "
                      "the warp (each feature point predicted from the others), mean")
        figures.value(f"{layout}_holdout_max_px", r["holdout_px_max"], "px", f"{on}: leave-one-out error, max")
        print(f"{layout:11s} texture {r['size'][0]}x{r['size'][1]}, align {np.mean(times):.2f} s/template; "
              f"dot landing error median {np.median(errors):.2f} px, p90 {np.percentile(errors, 90):.2f} px "
              f"({len(errors)} dots); leave-one-out {r['holdout_px_mean']:.1f} px mean, {r['holdout_px_max']:.1f} max")
    for layout in ("cylindrical", "reshaped"):
        other = layouts[layout]
        for name in BUILTIN_DRAWINGS:
            n, a, b = _agreement(head, align_template(builtin_template(name), head, handles), other,
                                 align_template(builtin_template(name), other, handles), handles)
            pa, pb = a[:, 3] > 0.5, b[:, 3] > 0.5
            iou = (pa & pb).sum() / max((pa | pb).sum(), 1)
            corr = np.corrcoef(a[:, 3], b[:, 3])[0, 1]
            print(f"makehuman vs {layout}, {name:10s}: {n} face vertices, painted IoU {iou:.3f}, "
                  f"alpha corr {corr:.3f}")
            pair = f"the {name} template aligned on the default head and on {LAYOUTS[layout]}, sampled at the same " \
                   f"{n} face vertices"
            figures.value(f"{layout}_{slug(name)}_iou", iou, "", f"{pair}: IoU of the painted vertices (alpha > 0.5)")
            figures.value(f"{layout}_{slug(name)}_alpha_corr", corr, "", f"{pair}: correlation of the alphas")
    other = layouts["cylindrical"]
    on_a = align_template(builtin_template("kumadori"), head, handles)
    n, a, b = _agreement(head, on_a, other, align_template(on_a.as_template(), other, handles), handles)
    pa, pb = a[:, 3] > 0.5, b[:, 3] > 0.5
    iou = (pa & pb).sum() / (pa | pb).sum()
    points = len(on_a.as_template().points)
    print(f"UV-drawn kumadori moved to the other unwrap: painted IoU {iou:.3f} ({points} feature points)")
    moved = ("the kumadori as aligned in the default head's UV space, taken as a template (its feature points "
             "the handles' pixels) and aligned on the cylindrical unwrap")
    figures.value("uv_drawn_moved_iou", iou, "", f"{moved}: IoU of the painted vertices against the original")
    figures.value("uv_drawn_points", points, "points", f"{moved}: feature points it carries")
    if not args.no_render:
        t0 = time.perf_counter()
        iou, painted_a, painted_b = cycles_iou()
        print(f"Cycles renders, kumadori on the MakeHuman UVs / the cylindrical UVs: {painted_a} / {painted_b} "
              f"painted pixels, IoU {iou:.3f} ({time.perf_counter() - t0:.0f} s)")
        figures.value("cycles_unwrap_iou", iou, "", "Cycles renders (200x200, 8 samples, seed 7) of the kumadori on "
                      "the default avatar and on a copy unwrapped cylindrically, anger 0 against 1: IoU of the pixels "
                      "the paint changes (sum of |RGB change| > 40)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
