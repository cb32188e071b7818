"""Figures for the emotional templates (core only, no Blender):

    EMOTIONAL_AVATAR_DATA=... python bench/templates.py

Alignment time; where the feature points land (dot template, centroid vs handle UV, output px);
leave-one-out error of the warp; per-vertex agreement of one template on two different unwraps.
"""

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests"), str(ROOT / "tests" / "core")]


def main() -> int:
    import cv2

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
        print(f"draw {name:10s} {time.perf_counter() - t0:.2f} s")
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
            print(f"makehuman vs {layout}, {name:10s}: {n} face vertices, painted IoU {iou:.3f}, "
                  f"alpha corr {np.corrcoef(a[:, 3], b[:, 3])[0, 1]:.3f}")
    other = layouts["cylindrical"]
    on_a = align_template(builtin_template("kumadori"), head, handles)
    n, a, b = _agreement(head, on_a, other, align_template(on_a.as_template(), other, handles), handles)
    pa, pb = a[:, 3] > 0.5, b[:, 3] > 0.5
    print(f"UV-drawn kumadori moved to the other unwrap: painted IoU {(pa & pb).sum() / (pa | pb).sum():.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
