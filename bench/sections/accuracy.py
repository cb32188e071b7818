"""Accuracy figures outside docs/performance.md: landmark jitter (docs/architecture.md) and the emotional
templates' alignment (docs/templates.md), from the ``jitter`` and ``templates`` benchmarks."""

from __future__ import annotations

import textwrap

from sections.format import Missing, command, figure, missing_line, num

LAYOUTS = ("makehuman", "cylindrical", "reshaped")
DRAWINGS = ("kumadori", "tears", "blush", "eye_rings")


def span(values, digits: int = 2) -> str:
    """``lo–hi`` of ``values`` (one number where both read the same)."""
    lo, hi = num(min(values), digits), num(max(values), digits)
    return lo if lo == hi else f"{lo}–{hi}"


def templates_figures(results: dict) -> list[str]:
    """The templates section's paragraph of figures (bench/templates.py)."""
    try:
        v = lambda key: figure(results, "templates", key)["median"]   # noqa: E731  (run once: the value)
        median = [v(f"{layout}_dot_median_px") for layout in LAYOUTS]
        p90 = [v(f"{layout}_dot_p90_px") for layout in LAYOUTS]
        unwrap = [v(f"cylindrical_{name}_iou") for name in DRAWINGS]
        reshaped = [v(f"reshaped_{name}_iou") for name in DRAWINGS]
        moved, points = v("uv_drawn_moved_iou"), v("uv_drawn_points")
        cycles = v("cycles_unwrap_iou")
    except Missing as exc:
        return missing_line("templates", exc)
    agrees = "agrees less" if moved < min(unwrap) else "agrees about as well"
    return textwrap.wrap(
        f"Figures ({command(results, 'templates')}, which runs `bench/templates.py`; the default head, the same head "
        "unwrapped cylindrically, and a reshaped head — wider brow, shallower, cylindrical UVs): aligning a "
        "template is set-up work, done once (its wall time, one unpinned run, is in `bench/RESULTS.md`); dots drawn on "
        f"the feature points land a median {span(median)} px (90th percentile {span(p90, 1)} px) from their "
        "handles' UVs on the three heads; on the re-unwrapped head the same template paints the same face vertices "
        f"(painted-vertex IoU {span(unwrap)} over the four built-in templates), and headless Cycles renders of both "
        f"show the kumadori on the same pixels (IoU {num(cycles, 2)} of the pixels the paint changes, 200x200, 8 "
        "samples; `tests/blender/test_templates_blender.py` checks the same). On the reshaped head the paint "
        "follows the features and the spline interpolates "
        f"between them (IoU {span(reshaped)} against the original head's vertices). A texture painted in one mesh's "
        f"UV space and moved to another unwrap by its {points:.0f} handle pixels alone {agrees} (IoU "
        f"{num(moved, 2)}): prefer templates drawn on a frontal face.", width=110, break_long_words=False,
        break_on_hyphens=False)


def jitter_crops(results: dict) -> str:
    """Jitter of the two-crop tracker against one crop, both unsmoothed (bench/jitter.py)."""
    try:
        two, one = (figure(results, "jitter", key)["median"] for key in ("raw_px", "one_crop_raw_px"))
    except Missing as exc:
        return f"not in this run: {exc.args[0]} missing; `bench/run_all.py --only jitter` measures it"
    return f"{num(two, 2)} px against {num(one, 2)} on a still face, {command(results, 'jitter')}"


BLOCKS = {"templates_figures": templates_figures}
INLINE = {"jitter_crops": jitter_crops}
