"""Live mode end to end under the bpy module: a video played at 30 fps as the camera, the real modal operator.

Measures, over ``--seconds`` of live mode on the default avatar (set up, with its accessories):
- latency from a frame coming off the source to its DriveFrame applied to the mesh (target: median <= 33 ms);
- main-thread work per timer tick (``live_tick`` through ``modal()``; target <= 5 ms), and separately the
  depsgraph update Blender's redraw does afterwards (``view_layer.update()``, evaluating the shape keys);
- backlog: results the main thread skipped and frames the worker never analyzed (newest-only capture);
- memory: resident set size every 10 s; after a 30 s warm-up (models, first previews) it must stay within
  5 MB, and the slope is printed in MB per minute. The bench keeps its own timings in arrays allocated up
  front (``Samples``), so they do not count in that growth.

Run from the project root:
    EMOTIONAL_AVATAR_DATA=... .venv/blender45/bin/python bench/live_latency.py --seconds 600
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
SHARED = Path(os.environ.get("EMOTIONAL_AVATAR_SHARED", ROOT.parent / "shared")) / "data"
WARM_UP = 30.0               # s before memory is expected to be flat


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


class Samples:
    """Up to ``capacity`` float timings in a float64 array allocated and touched up front.

    Python lists of floats (40 bytes a value, at 60 ticks a second) grew the process by 0.3 MB/min,
    half of the slope the memory check used to see; this array keeps the bench out of its own figure.
    """

    def __init__(self, capacity: int):
        import numpy as np

        self._values = np.full(capacity, np.nan)       # written now, so its pages are resident from the start
        self.count = 0

    def append(self, value: float) -> None:
        if self.count < len(self._values):
            self._values[self.count] = value
            self.count += 1

    def __len__(self) -> int:
        return self.count

    @property
    def values(self):
        return self._values[:self.count]


def pct(samples, q):
    values = sorted(samples.values)
    return float(values[min(len(values) - 1, int(q * len(values)))]) * 1000 if values else float("nan")


def start_live(video: str, fps: float = 30.0, accessories: bool = True):
    """Live mode on the set-up default avatar (and accessories), ``video`` as a paced, looping camera.

    Returns (the extension's live-operator module, the running LiveRun) once the worker is running.
    """
    import bpy
    from emotional_avatar.cli.blender_layer import register_extension
    from emotional_avatar.live.paced import PacedSource

    live = sys.modules[f"{register_extension().__name__}.operators.live"]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.avatar.add_default_avatar()
    bpy.ops.avatar.setup_avatar()
    head = bpy.context.active_object
    if accessories:
        bpy.ops.avatar.add_default_accessories()
        bpy.context.view_layer.objects.active = head
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind, settings.video_path, settings.loop_video = 'VIDEO', video, True
    settings.mirror_mix = 0.5                       # exercise both the key values and the per-vertex live key
    settings.show_preview = True
    live.source_factory = lambda s, paced=True: (lambda: PacedSource(video, fps=fps, loop=True))
    assert bpy.ops.avatar.live('EXEC_DEFAULT') == {'RUNNING_MODAL'}
    run = live.active_run()
    while run.session.state == "starting":
        time.sleep(0.01)
    return live, run


def paced_ticks(seconds: float, step: float):
    """Yield (now, seconds since start) once per ``step`` for ``seconds``, as Blender's timer would."""
    t0 = time.perf_counter()
    next_tick = t0
    while (now := time.perf_counter()) - t0 < seconds:
        if now < next_tick:
            time.sleep(next_tick - now)
            now = time.perf_counter()
        next_tick += step
        yield now, now - t0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="length of the live run (default 120)")
    parser.add_argument("--video", default=str(SHARED / "video" / "sad_to_happy_640x360.mp4"))
    parser.add_argument("--fps", type=float, default=30.0, help="rate the video is played at (default 30)")
    parser.add_argument("--no-accessories", action="store_true")
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()

    import cv2
    import numpy as np
    import bpy

    cv2.setNumThreads(1)
    fps = args.fps
    live, run = start_live(args.video, fps, accessories=not args.no_accessories)
    timer = SimpleNamespace(type='TIMER', value='NOTHING')
    next_mem = 0.0
    capacity = int(args.seconds / live.TIMER_STEP) + 64   # ticks are paced: at most one per TIMER_STEP
    latencies, ticks, updates = Samples(capacity), Samples(capacity), Samples(capacity)
    memory = []
    seen = 0
    t0 = time.perf_counter()
    for _, since in paced_ticks(args.seconds, live.TIMER_STEP):
        applied = run.applied
        s = time.perf_counter()
        result = run.operator.modal(bpy.context, timer)
        ticks.append(time.perf_counter() - s)
        if result != {'PASS_THROUGH'}:
            print("live mode ended early:", run.last_report, file=sys.stderr)
            return 1
        if run.applied > applied:
            latencies.append(run.latencies[-1])
            s = time.perf_counter()
            bpy.context.view_layer.update()          # what the redraw after the tick evaluates
            updates.append(time.perf_counter() - s)
        if since >= next_mem:
            memory.append((round(since, 1), round(rss_mb(), 1)))
            next_mem += 10.0
        seen = run.session.frames
    elapsed = time.perf_counter() - t0
    session = run.session
    dropped = session.dropped
    bpy.ops.avatar.live_stop()
    warm = [(t, m) for t, m in memory if t >= WARM_UP] or memory[-2:]
    slope = float(np.polyfit([t for t, _ in warm], [m for _, m in warm], 1)[0]) * 60 if len(warm) > 1 else 0.0
    figures = {
        "seconds": round(elapsed, 1), "video_fps": fps, "results": seen, "applied": run.applied,
        "results_per_s": round(seen / elapsed, 2),
        "latency_ms": {"median": round(pct(latencies, 0.5), 2), "p95": round(pct(latencies, 0.95), 2),
                       "max": round(pct(latencies, 1.0), 2)},
        "tick_ms": {"median": round(pct(ticks, 0.5), 3), "p95": round(pct(ticks, 0.95), 3),
                    "p99": round(pct(ticks, 0.99), 3), "max": round(pct(ticks, 1.0), 3)},
        "depsgraph_update_ms": {"median": round(pct(updates, 0.5), 2), "p95": round(pct(updates, 0.95), 2)},
        "skipped_results": run.skipped, "frames_not_analysed": dropped, "previews": run.previews,
        "rss_mb_after_warm_up": warm[0][1], "rss_mb_end": memory[-1][1],
        "rss_mb_per_minute_after_warm_up": round(slope, 2),
        "rss_mb_samples": memory,
    }
    checks = {"latency median <= 33 ms": figures["latency_ms"]["median"] <= 33.0,
              "tick median <= 5 ms": figures["tick_ms"]["median"] <= 5.0,
              "tick p95 <= 5 ms": figures["tick_ms"]["p95"] <= 5.0,
              "no backlog (skipped + not analyzed <= 2% of frames)":
                  run.skipped + dropped <= 0.02 * max(seen + dropped, 1),
              f"memory flat (growth after {WARM_UP:.0f} s warm-up <= 5 MB)":
                  memory[-1][1] - warm[0][1] <= 5.0}
    figures["checks"] = checks
    print(json.dumps(figures, indent=1))
    hand_over(figures)
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return 0 if all(checks.values()) else 1


def hand_over(result: dict) -> None:
    """The headline figures to bench/run_all.py (bench/figures.py)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import figures as bench_figures

    what = (f"live mode in the bpy module over {result['seconds']:.0f} s, a {result['video_fps']:.0f} fps video as "
            "the camera, modal() called every 1/60 s")
    for name, label in (("latency_ms", "capture of a frame -> its result applied to the mesh"),
                        ("tick_ms", "main-thread work per timer event"),
                        ("depsgraph_update_ms", "view_layer.update() after an applied frame")):
        for q in ("median", "p95"):
            bench_figures.value(f"{name.replace('_ms', '')}_{q}", result[name][q], "ms", f"{label}, {q}; {what}")


if __name__ == "__main__":
    sys.exit(main())
