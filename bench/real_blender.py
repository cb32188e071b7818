"""Figures from the real Blender (Debian's 4.3 with a window under Xvfb, software OpenGL, 2 cores).

    python bench/real_blender.py            # reads build/real_blender/report.json (tests/real_blender)
    python bench/real_blender.py --run      # runs the scenario first (root needed; ~2 min)

What each figure includes:
- live fps: avatar updates applied per second of wall time, measured over 20 s with the 3D view
  visible, then 10 s with that area switched to a Text Editor (the viewport's redraw is the cost);
- latency: capture of a frame -> its result applied to the mesh on the main thread (median, p95);
- main-thread tick: one live timer tick's work (take the result, write keys and mesh, the preview,
  the panel), without Blender's own depsgraph evaluation and redraw that follow it;
- redraws: draw-handler calls per second of the 3D view, the sidebar, Properties and the Outliner;
- event-loop gap: time between two passes of Blender's event loop (a timer asking to run at once),
  i.e. how long the UI is unresponsive at a stretch, our tick, depsgraph and redraws included;
- bake rate: the modal bake of the 472-frame sample, from the click to the keys written (model load
  and the basis fits included).
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
OUT = ROOT / "build" / "real_blender"


def run_scenario() -> None:
    zips = sorted((ROOT / "build" / "extension").glob("emotional_avatar-*-linux_x64.zip"))
    if not zips:
        sys.exit("no zip: run scripts/build_extension.py --platform linux-x64 first")
    subprocess.run(["bash", str(ROOT / "tests" / "real_blender" / "run.sh"), str(zips[-1]), str(OUT)], check=True)


def figures(report: dict) -> list[tuple[str, str]]:
    steps = report["steps"]
    rows = []
    for view in ("visible", "hidden"):
        live = steps["live"][view]
        rd = live["redraws_per_s"]
        rows += [
            (f"live, 3D view {view}: fps / latency median, p95",
             f"{live['fps']:.1f} fps / {live['latency_ms']['median']:.0f} ms, {live['latency_ms']['p95']:.0f} ms"),
            (f"live, 3D view {view}: main-thread tick median, p95",
             f"{live['tick_ms']['median']:.1f} ms, {live['tick_ms']['p95']:.1f} ms"),
            (f"live, 3D view {view}: event-loop gap median, p95 (UI unresponsive at a stretch)",
             f"{live['loop_gap_ms']['median']:.0f} ms, {live['loop_gap_ms']['p95']:.0f} ms"),
            (f"live, 3D view {view}: redraws/s (3D view, sidebar, Properties, Outliner)",
             ", ".join(f"{rd[k]:.1f}" for k in ("view3d", "sidebar", "properties", "outliner"))),
        ]
    bake = steps["bake"]
    rows.append(("modal bake, 472 frames (models and basis included)",
                 f"{bake['seconds']:.1f} s = {472 / bake['seconds']:.0f} frames/s"))
    for name, t in steps["avatar"]["timings"].items():
        rows.append((name, f"{t['seconds']:.1f} s"))
    rows.append(("install the zip (package_install_files)", f"{steps['install']['seconds']:.1f} s"))
    rows.append(("calibration wizard, 2 x 6 frames of the smile video", f"{steps['calibrate']['seconds']:.1f} s"))
    return rows


def record(report: dict, path: Path) -> None:
    """Hand the figures to run_all (bench/figures.py), each saying it comes from the real Blender's scenario."""
    import figures

    when = datetime.datetime.fromtimestamp(path.stat().st_mtime, datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    source = f"real Blender {report['blender']} under Xvfb, software GL, the scenario's report.json of {when}"
    steps = report["steps"]
    for view in ("visible", "hidden"):
        live = steps["live"][view]
        figures.value(f"{view}_fps", live["fps"], "fps", f"live mode, 3D view {view}: avatar updates applied per "
                      f"second of wall time; {source}")
        for name, what in (("latency_ms", "capture of a frame -> its result applied to the mesh"),
                           ("tick_ms", "one live timer tick's work on the main thread, without Blender's depsgraph "
                                       "and redraw"),
                           ("loop_gap_ms", "gap between two passes of Blender's event loop (tick, depsgraph, "
                                           "redraws)")):
            for q in ("median", "p95"):
                figures.value(f"{view}_{name.replace('_ms', '')}_{q}", live[name][q], "ms",
                              f"live mode, 3D view {view}: {what}, {q} over the run; {source}")
        for area, rate in live["redraws_per_s"].items():
            figures.value(f"{view}_redraws_{area}", rate, "per s", f"live mode, 3D view {view}: redraws per second "
                          f"of the {area} area; {source}")
    figures.value("bake_seconds", steps["bake"]["seconds"], "s", f"modal bake of the 472-frame sample, click to keys "
                  f"(model load and basis fits included); {source}")
    for name, t in steps["avatar"]["timings"].items():
        figures.value(name.split(".")[-1] + "_seconds", t["seconds"], "s", f"the operator {name} as clicked; {source}")
    figures.value("install_seconds", steps["install"]["seconds"], "s", f"package_install_files of the zip; {source}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="run the real-Blender scenario first")
    args = parser.parse_args(argv)
    if args.run:
        run_scenario()
    report = json.loads((OUT / "report.json").read_text())
    record(report, OUT / "report.json")
    print(f"Blender {report['blender']} (Python {report['python']}), window 1600x1000 under Xvfb, software GL")
    for name, value in figures(report):
        print(f"{name:75s} {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
