"""A 10-minute live soak in the real Blender: memory, threads, file descriptors and handlers over time.

    EA_SOAK_SECONDS=600 .venv/blender45/bin/python -m pytest tests/real_blender     # the scenario + the soak
    python bench/real_blender_soak.py [--run] [--seconds 600]                      # prints the figures

What it includes: the real-Blender scenario's live step repeated as one long run (the sample video looped,
the 3D view visible, Solid shading), sampled every 15 s from inside Blender (``/proc/self/status``,
``/proc/self/fd``, ``bpy.app.handlers``, ``bpy.data``). The first minute (model load, caches) is reported
apart: growth is measured from the first sample at or after 60 s to the last.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "build" / "real_blender"


def run(seconds: float) -> None:
    zips = sorted((ROOT / "build" / "extension").glob("emotional_avatar-*-linux_x64.zip"))
    if not zips:
        sys.exit("no zip: run scripts/build_extension.py --platform linux-x64 first")
    env = {**os.environ, "EA_SOAK_SECONDS": str(seconds)}
    subprocess.run(["bash", str(ROOT / "tests" / "real_blender" / "run.sh"), str(zips[-1]), str(OUT)],
                   check=True, env=env)


def summary(soak: dict) -> list[str]:
    samples = soak["samples"]
    settled = [x for x in samples if x["t"] >= 60.0] or samples
    first, last = settled[0], settled[-1]
    minutes = max((last["t"] - first["t"]) / 60.0, 1e-9)
    lines = [f"soak: {soak['seconds']:.0f} s of live mode, {len(samples)} samples, "
             f"{last['applied']} frames applied ({last['applied'] / max(last['t'], 1e-9):.1f} fps)",
             f"resident memory: {samples[0]['rss_mb']:.0f} MB at {samples[0]['t']:.0f} s, "
             f"{first['rss_mb']:.0f} MB at {first['t']:.0f} s, {last['rss_mb']:.0f} MB at {last['t']:.0f} s "
             f"({last['rss_mb'] - first['rss_mb']:+.1f} MB, {(last['rss_mb'] - first['rss_mb']) / minutes:+.2f} MB/min "
             f"after the first minute; peak {max(x['rss_mb'] for x in settled):.0f} MB)"]
    for name in ("os_threads", "python_threads", "fds", "handlers", "images", "actions"):
        values = [x[name] for x in settled]
        lines.append(f"{name}: {min(values)}..{max(values)}" + (" (flat)" if min(values) == max(values) else " (CHANGED)"))
    lines.append(f"after stop: our threads {soak['threads_after'] or 'none'}, "
                 f"OS threads {soak['after']['os_threads']}, fds {soak['after']['fds']}")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="run the scenario with the soak first (root, ~13 min)")
    parser.add_argument("--seconds", type=float, default=600.0)
    args = parser.parse_args(argv)
    if args.run:
        run(args.seconds)
    report = json.loads((OUT / "report.json").read_text())
    soak = report["steps"].get("soak")
    if soak is None:
        print("no soak in build/real_blender/report.json: run with --run (or EA_SOAK_SECONDS=600)")
        return 1
    print("\n".join(summary(soak)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
