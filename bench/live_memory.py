"""Where live mode's resident memory goes: RSS against glibc's bytes in use, Python's blocks and tracemalloc.

The live loop of ``bench/live_latency.py`` (same avatar, source and stand-in timer) with nothing recorded per
tick; every 10 s it prints VmRSS, RssAnon, glibc ``mallinfo2`` (arena bytes from the system, bytes in use,
free bytes kept, mmapped chunks), ``sys.getallocatedblocks()`` and, with ``--trace``, tracemalloc's total.
``--trim`` calls ``malloc_trim(0)`` after the 30 s warm-up and at the end: what it releases is free memory
the allocator kept resident, not live data. At the end: the Python object types that grew in number and,
with ``--trace N``, the allocation sites (N frames) that grew most since the warm-up. Linux / glibc only.

    EMOTIONAL_AVATAR_SHARED=... EMOTIONAL_AVATAR_DATA=... .venv/blender53/bin/python bench/live_memory.py --seconds 240 --trim
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import gc
import json
import os
import sys
import tracemalloc
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
SHARED = Path(os.environ.get("EMOTIONAL_AVATAR_SHARED", ROOT.parent / "shared")) / "data"
sys.path.insert(0, str(ROOT / "bench"))
from live_latency import WARM_UP, paced_ticks, start_live  # noqa: E402  (the same live loop)


class MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                              "fsmblks", "uordblks", "fordblks", "keepcost")]


libc = ctypes.CDLL("libc.so.6")
libc.mallinfo2.restype = MallInfo2


def sample() -> dict:
    out = {}
    for line in Path("/proc/self/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "RssAnon"):
            out[key] = round(int(value.split()[0]) / 1024, 2)
    m = libc.mallinfo2()
    out.update(arena=round(m.arena / 2**20, 2), in_use=round(m.uordblks / 2**20, 2),
               free=round(m.fordblks / 2**20, 2), mmapped=round(m.hblkhd / 2**20, 2),
               py_blocks=sys.getallocatedblocks())
    if tracemalloc.is_tracing():
        out["traced"] = round(tracemalloc.get_traced_memory()[0] / 2**20, 2)
    return out


def trim(when: str) -> None:
    before = sample()["VmRSS"]
    libc.malloc_trim(0)
    after = sample()
    print(f"malloc_trim at {when}: RSS {before} -> {after['VmRSS']} MB, in use {after['in_use']} MB", flush=True)


def type_counts() -> collections.Counter:
    gc.collect()
    return collections.Counter(type(o).__name__ for o in gc.get_objects())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=240.0)
    parser.add_argument("--trace", type=int, default=0, help="tracemalloc frames per allocation (0 = off; slows the worker)")
    parser.add_argument("--trim", action="store_true", help="malloc_trim(0) after the warm-up and at the end")
    parser.add_argument("--video", default=str(SHARED / "video" / "sad_to_happy_640x360.mp4"))
    args = parser.parse_args()

    import cv2
    import numpy as np
    import bpy

    cv2.setNumThreads(1)
    live, run = start_live(args.video)
    timer = SimpleNamespace(type='TIMER', value='NOTHING')
    if args.trace:
        tracemalloc.start(args.trace)
    next_sample = 0.0
    samples, types0, snapshot0 = [], None, None
    for _, since in paced_ticks(args.seconds, live.TIMER_STEP):
        applied = run.applied
        if run.operator.modal(bpy.context, timer) != {'PASS_THROUGH'}:
            print("live mode ended early:", run.last_report, file=sys.stderr)
            return 1
        if run.applied > applied:
            bpy.context.view_layer.update()
        if since >= next_sample:
            next_sample += 10.0
            samples.append({"t": round(since, 1), **sample()})
            print(json.dumps(samples[-1]), flush=True)
            if types0 is None and since >= WARM_UP:
                if args.trim:
                    trim("warm-up")
                types0 = type_counts()
                snapshot0 = tracemalloc.take_snapshot() if args.trace else None
    print(f"results {run.session.frames}, skipped {run.skipped}, not analyzed {run.session.dropped}")
    types1 = type_counts()
    grown = sorted(((types1[k] - types0.get(k, 0), k) for k in types1), reverse=True)[:10]
    print("object types grown since the warm-up:", [(k, n) for n, k in grown if n > 0])
    if snapshot0 is not None:
        stats = tracemalloc.take_snapshot().compare_to(snapshot0, "traceback")
        for title, top in (("bytes", stats[:6]), ("blocks", sorted(stats, key=lambda s: -s.count_diff)[:6])):
            print(f"allocation sites grown most since the warm-up, by {title}:")
            for stat in top:
                print(stat)
                for line in stat.traceback.format()[-6:]:
                    print("   ", line)
    warm = [s for s in samples if s["t"] >= WARM_UP + 10]     # the sample after the warm-up (and any trim)
    for key in ("VmRSS", "RssAnon", "arena", "in_use", "py_blocks", "traced"):
        if len(warm) > 1 and key in warm[0]:
            slope = np.polyfit([s["t"] for s in warm], [s[key] for s in warm], 1)[0] * 60
            print(f"{key}: {warm[0][key]} -> {warm[-1][key]} ({slope:+.3f} a minute)")
    if args.trim:
        trim("the end")
    bpy.ops.avatar.live_stop()
    sys.stdout.flush()
    os._exit(0)                 # skip bpy's static destructors (see tests/conftest.py)


if __name__ == "__main__":
    sys.exit(main())
