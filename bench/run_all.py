"""Run every benchmark (or some), each in its own process, and write bench/RESULTS.md and bench/summary.json.

    .venv/blender45/bin/python bench/run_all.py                  # every benchmark in BENCHMARKS
    .venv/blender45/bin/python bench/run_all.py --only speed deform
    .venv/blender45/bin/python bench/run_all.py --quick          # fewer repeats, shorter runs -> build/bench_quick/
    .venv/blender45/bin/python bench/run_all.py --list
    .venv/blender45/bin/python bench/run_all.py --compare A.json B.json   # is B within A's stated spread?

Where things go: the full results (every run's figures, samples summarised, the code each timed, logs) go to
build/bench/results.json and build/bench/logs/ (git-ignored); bench/RESULTS.md (every figure, for a reader)
and bench/summary.json (only the figures the documents quote, ``bench/readme_table.py``) are committed, and
the generated blocks of README.md and docs/*.md are rewritten from the summary.

Each benchmark runs as a child process (``bench/pinned.py SCRIPT ARGS``) ``repeats`` times. Where its
claims say one core, the child gets OMP/OPENBLAS/MKL/NUMEXPR_NUM_THREADS=1 in its environment (set before
numpy loads), ``os.sched_setaffinity`` to one CPU and a threadpoolctl limit of one thread. Benchmarks hand
their figures over through ``bench/figures.py`` (one JSON line each); per-frame samples become a median and
a p95 per run, and over the runs the median of those, with the lowest and highest run as the spread.
A pinned benchmark's figures are then pooled with every earlier session on record that timed the same
code (``bench/timing_history.py``, ``bench/timing_history.json``): one sitting's spread understates what the
next day on this shared machine does. Then bench/readme_table.py rewrites the documents' blocks.

A benchmark whose script is not in the tree (yet) is skipped with a note; add a row to BENCHMARKS to
register a new one (``python`` names the environment: ``blender45`` or ``blender53`` under .venv).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "bench"
RESULTS_MD = BENCH / "RESULTS.md"
FULL_JSON = ROOT / "build" / "bench" / "results.json"
SUMMARY_JSON = BENCH / "summary.json"
QUICK_JSON = ROOT / "build" / "bench_quick" / "results.json"
TIME_UNITS = ("s", "ms")
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
                    "VECLIB_MAXIMUM_THREADS")


@dataclass(frozen=True)
class Benchmark:
    """One registered benchmark: how run_all starts it and how often."""

    name: str
    script: str                         # under bench/
    args: tuple = ()
    quick_args: tuple | None = None     # replaces ``args`` with --quick
    repeats: int = 3                    # separate processes; deterministic figures need 1
    one_core: bool = True               # its claims say one core: pin it
    python: str = "blender45"
    timeout: int = 900                  # seconds per process
    note: str = ""
    env: dict = field(default_factory=dict)


# The registry. Order is run order. Deterministic benchmarks (accuracies) run once; timings three times.
BENCHMARKS = (
    Benchmark("speed", "speed.py", ("--repeats", "2"), ("--repeats", "1"),
              note="per-frame analysis at 640x480 (smile video padded), every stage"),
    Benchmark("deform", "deform_speed.py", ("--no-follow",), ("--no-follow", "--sizes", "4k", "17k"), repeats=2,
              note="thin-shell basis at 4k-70k vertices against libigl and Blender's modifiers"),
    Benchmark("follow", "deform_speed.py", ("--follow-only",), repeats=2,
              note="accessories following the face: ours against Surface Deform, with the mhclo ground truth"),
    Benchmark("animation", "animation_speed.py", (), ("--repeats", "1", "--no-bake"),
              note="per-frame step + apply + depsgraph in the bpy module; bake of the 472-frame sample"),
    Benchmark("setup", "setup_speed.py", (), ("--heads", "default"),
              note="Avatar Set-up on the default avatar and on heads made from it by code"),
    Benchmark("occlusion", "occlusion.py", ("--videos",), repeats=2,
              note="face-visibility confidence on the two videos, and its per-frame cost"),
    Benchmark("photos", "photos.py", repeats=1, one_core=False, note="person-independent expression on photos"),
    Benchmark("videos", "videos.py", repeats=1, one_core=False, note="per-user expression on the two videos"),
    Benchmark("jitter", "jitter.py", repeats=1, one_core=False,
              note="landmark jitter on the still segment (two crops, one crop) and One Euro lag on the smile onset"),
    Benchmark("robustness", "robustness.py", repeats=1, one_core=False,
              note="faces found under stress: a hand over the face, small, grey, tiny and rolled faces, noise"),
    Benchmark("templates", "templates.py", repeats=1, one_core=False,
              note="emotional-template alignment: dot landing, agreement across unwraps (its seconds not pinned)"),
    Benchmark("accessory_truth", "accessory_truth.py", repeats=1, one_core=False,
              note="MakeHuman accessories registered with ST points and following face units, against their "
                   ".mhclo fit"),
    Benchmark("accessory_registration", "accessory_registration.py", ("--runs", "10", "--seed", "4242"),
              ("--runs", "2", "--seed", "4242"), repeats=1, one_core=False, timeout=1800,
              note="MakeHuman proxies registered from rough placements (seed 4242), the .mhclo import, "
                   "rigid glasses"),
    Benchmark("accessories", "accessories_speed.py", ("--reps", "2"), ("--reps", "1"), repeats=1, one_core=False,
              note="Add Default Accessories, one BLAS thread against default threads (not pinned: it compares them)"),
    Benchmark("live_latency", "live_latency.py", ("--seconds", "30"), ("--seconds", "10"), repeats=1, one_core=False,
              note="live mode end to end in the bpy module (30 s; not pinned: capture and analysis run on a worker)"),
    Benchmark("avatar_sessions", "avatar_sessions.py", ("--seed", "0", "--sessions", "1"), repeats=1, one_core=False,
              timeout=3600, note="per-user expression on avatar renders: draw 0, its first session (Workbench, "
              "100 renders, cached in build/avatar_renders; the four sessions' Cycles renders take over an hour on "
              "this shared machine: `bench/avatar_sessions.py --seed 0` by hand)"),
    Benchmark("avatar_sessions_geometry", "avatar_sessions.py", ("--seed", "0", "--sessions", "1", "--geometry-only"),
              repeats=1, one_core=False, timeout=3600,
              note="as avatar_sessions, calibrated on the geometry alone (`calibrate --geometry-only`)"),
    Benchmark("real_blender", "real_blender.py", repeats=1, one_core=False,
              note="figures of the last real-Blender scenario run (build/real_blender/report.json)"),
    Benchmark("test_run", "suite_durations.py", repeats=1, one_core=False,
              note="durations of the last scripts/test.sh run (build/test_run.json, written by it)"),
    Benchmark("recognition_photos", "recognition_photos.py", repeats=1, one_core=False, timeout=1800,
              note="person-independent recognition on the labelled photos, stills mode, leave-subjects-out: "
              "test-time options chosen on the dev half, reported on the test half; network + geometry reference"),
    Benchmark("recognition_videos", "recognition_videos.py", repeats=1, one_core=False, timeout=1800,
              note="per-user calibration on the two videos: the calibration's report against a held-out test, "
              "seven splits each; the person-independent network raw per frame"),
    Benchmark("recognition_videos_stills", "recognition_videos.py", ("--stills",), repeats=1, one_core=False,
              timeout=1800, note="as recognition_videos, every frame read as a photo (a fresh detection each)"),
    Benchmark("recognition_sessions", "recognition_sessions.py", repeats=1, one_core=False, timeout=1800,
              note="cross-session stand-in: calibrated as recorded, tested relit, neutral adaptation off / on"),
    Benchmark("expression_legibility", "expression_legibility.py", repeats=1, one_core=False, timeout=3600,
              note="the EA keys on the default avatar (topknot, eyebrows), 512 px, yaws -15/0/+15, Workbench + "
              "Cycles, at 0.5 and 1.0, judged by the project's network and the geometry rules"),
    Benchmark("bake_transfer", "bake_transfer.py", repeats=1, one_core=False, timeout=2400,
              note="the default bake (head turn off) on the two videos: the person's and the avatar's class "
              "agree, 24 frames a video, Workbench 512 px"),
    Benchmark("foreign_heads", "foreign_heads.py", repeats=1, one_core=False, timeout=2400,
              note="Avatar Set-up and every EA key at 1.0 on the default head and six heads made by code (set-up "
              "seconds: one unpinned run on the shared machine)"),
)
# Registered but left out of a run without --only (too long for every run; listed in RESULTS.md as such).
NOT_BY_DEFAULT = {"avatar_renders": "avatar_renders.py", "live_memory": "live_memory.py"}


def discovered_extra() -> list[Benchmark]:
    """bench/recognition_*.py scripts not in the registry yet: run once, unpinned, with a note."""
    known = {b.script for b in BENCHMARKS} | set(NOT_BY_DEFAULT.values())
    return [Benchmark(p.stem, p.name, repeats=1, one_core=False, note="discovered (not in the registry)")
            for p in sorted(BENCH.glob("recognition_*.py")) if p.name not in known]


# -- the machine ----------------------------------------------------------------------------------------
def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def loadavg() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def git_commit() -> str:
    def git(*args):
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True).stdout.strip()

    dirty = git("status", "--porcelain", "--untracked-files=no")
    return git("rev-parse", "--short=10", "HEAD") + (" (with uncommitted changes)" if dirty else "")


def versions(python: Path) -> dict:
    """Versions of python, numpy, scipy, OpenCV, bpy in one environment (asked of that interpreter)."""
    code = ("import json, sys, numpy, scipy\n"
            "v = {'python': sys.version.split()[0], 'numpy': numpy.__version__, 'scipy': scipy.__version__}\n"
            "try:\n import cv2; v['opencv'] = cv2.__version__\nexcept Exception: pass\n"
            "try:\n import bpy; v['bpy'] = bpy.app.version_string\nexcept Exception: pass\n"
            "print(json.dumps(v)); sys.stdout.flush()\nimport os; os._exit(0)\n")
    out = subprocess.run([str(python), "-c", code], capture_output=True, text=True, timeout=120)
    lines = [line for line in out.stdout.splitlines() if line.startswith("{")]
    return json.loads(lines[-1]) if lines else {"error": out.stderr[-300:]}


def machine(pythons: set[Path], cpu: int) -> dict:
    return {"host": platform.node(), "cpu_model": cpu_model(), "cpus": os.cpu_count(),
            "pinned_cpu": cpu, "os": platform.platform(),
            "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "git_commit": git_commit(), "loadavg_start": loadavg(),
            "versions": {str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p): versions(p)
                         for p in sorted(pythons)}}


# -- running ------------------------------------------------------------------------------------------
def interpreter(bench: Benchmark) -> Path:
    return ROOT / ".venv" / bench.python / "bin" / "python"


def child_env(bench: Benchmark, figures_path: Path, cpu: int) -> dict:
    env = dict(os.environ, EA_BENCH_FIGURES=str(figures_path), PYTHONUNBUFFERED="1", **bench.env)
    env.setdefault("EMOTIONAL_AVATAR_SHARED", str(ROOT.parent / "shared"))
    if bench.one_core:
        env.update({v: "1" for v in THREAD_VARIABLES}, EA_BENCH_CPU=str(cpu), EA_BENCH_ONE_THREAD="1")
    return env


def run_once(bench: Benchmark, args: tuple, cpu: int, log) -> tuple[list[dict], float, int]:
    """One process: (figure rows, seconds, exit code); its output goes to ``log``."""
    with tempfile.NamedTemporaryFile("r", suffix=".jsonl", delete=False) as handle:
        path = Path(handle.name)
    command = [str(interpreter(bench)), str(BENCH / "pinned.py"), str(BENCH / bench.script), *args]
    start = time.perf_counter()
    try:
        code = subprocess.run(command, cwd=ROOT, env=child_env(bench, path, cpu), stdout=log,
                              stderr=subprocess.STDOUT, timeout=bench.timeout).returncode
    except subprocess.TimeoutExpired:
        code = -9
    seconds = time.perf_counter() - start
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    path.unlink()
    return rows, seconds, code


def command_line(bench: Benchmark) -> str:
    """How a reader re-runs this one benchmark (the documents' command column)."""
    return f"bench/run_all.py --only {bench.name}"


def run_benchmark(bench: Benchmark, quick: bool, cpu: int, logs: Path) -> dict:
    """Every repeat of one benchmark, aggregated."""
    args = bench.quick_args if quick and bench.quick_args is not None else bench.args
    repeats = 1 if quick else bench.repeats
    entry = {"script": f"bench/{bench.script}", "args": list(args), "repeats": repeats, "one_core": bench.one_core,
             "python": bench.python, "note": bench.note, "command": command_line(bench)}
    if not (BENCH / bench.script).exists():
        print(f"[{bench.name}] skipped: bench/{bench.script} is not in the tree", flush=True)
        return {**entry, "status": "missing"}
    if not interpreter(bench).exists():
        print(f"[{bench.name}] skipped: no .venv/{bench.python}", flush=True)
        return {**entry, "status": "no environment"}
    runs, metas, seconds, codes = [], [], [], []
    with (logs / f"{bench.name}.log").open("w") as log:
        for r in range(repeats):
            print(f"[{bench.name}] run {r + 1}/{repeats} ...", end=" ", flush=True)
            rows, s, code = run_once(bench, args, cpu, log)
            print(f"{s:.0f} s, exit {code}, {sum('key' in x for x in rows)} figures", flush=True)
            runs.append([x for x in rows if "key" in x])
            metas += [x["meta"] for x in rows if "meta" in x]
            seconds.append(round(s, 1))
            codes.append(code)
    hashes = {m["code"]["hash"] for m in metas if "code" in m}
    status = ("ok" if all(c == 0 for c in codes) and len(hashes) <= 1 else
              f"exit codes {codes}" if any(codes) else "the code changed between runs")
    printed = printed_lines(logs / f"{bench.name}.log")
    code = next((m["code"] for m in reversed(metas) if "code" in m), None)
    return {**entry, "status": status, "seconds": seconds, "pinning": metas[0] if metas else None, "code": code,
            "log": str((logs / f"{bench.name}.log").relative_to(ROOT)) if logs.is_relative_to(ROOT) else None,
            "figures": aggregate(runs), "printed": printed if not any(runs) or status != "ok" else []}


NOISE = ("Read ", "Saved:", "Time:", "Fra:", "EGL Error", "Info:", "Blender quit", "Warning:", "Color management")


def printed_lines(log: Path, keep: int = 80) -> list[str]:
    """The benchmark's own printed lines (Blender's chatter left out), the last ``keep`` of them."""
    lines = [line.rstrip() for line in log.read_text(errors="replace").splitlines()]
    return [line for line in lines if line.strip() and not line.lstrip().startswith(NOISE)][-keep:]


# -- aggregation --------------------------------------------------------------------------------------
def aggregate(runs: list[list[dict]]) -> dict:
    """Per figure key: the median over runs of each run's median (and p95), with the lowest and highest run."""
    keys = list(dict.fromkeys(row["key"] for rows in runs for row in rows))
    out = {}
    for key in keys:
        rows = [row for rows in runs for row in rows if row["key"] == key]
        first = rows[0]
        figure = {"unit": first["unit"], "what": first["what"], "runs": len(rows)}
        if "samples" in first:
            medians = [float(np.median(r["samples"])) for r in rows]
            p95s = [float(np.percentile(r["samples"], 95)) for r in rows]
            figure.update(kind="samples", n_per_run=len(first["samples"]), **spread("median", medians),
                          **spread("p95", p95s))
        else:
            figure.update(kind="value", **spread("median", [float(r["value"]) for r in rows]))
        out[key] = figure
    return out


def spread(name: str, values: list[float]) -> dict:
    return {name: statistics.median(values), f"{name}_low": min(values), f"{name}_high": max(values),
            f"{name}_runs": values}


# -- RESULTS.md -----------------------------------------------------------------------------------------
def number(x: float) -> str:
    """Three significant digits, no exponent for everyday sizes."""
    if x == 0:
        return "0"
    digits = max(0, 2 - int(np.floor(np.log10(abs(x)))))
    return f"{x:.{min(digits, 6)}f}"


def figure_text(f: dict) -> str:
    def part(name):
        text = f"{number(f[name])} {f['unit']}"
        if f.get("sessions", 1) > 1:
            mine = f["this_session"][name]
            text += (f" ({f['runs']} runs in {f['sessions']} sessions: {number(f[name + '_low'])}-"
                     f"{number(f[name + '_high'])}; this session {number(mine)})")
        elif f["runs"] > 1:
            text += f" (runs {number(f[name + '_low'])}-{number(f[name + '_high'])})"
        return text

    if f["kind"] == "samples":
        return f"median {part('median')}; p95 {part('p95')}; {f['n_per_run']} samples a run"
    return part("median")


def results_markdown(results: dict, previous_markdown: str = "") -> str:
    """RESULTS.md for ``results``; a benchmark carried over from the summary (not re-run, and no full results
    on this machine) keeps its section of ``previous_markdown``."""
    m = results["machine"]
    lines = ["# Benchmark results", "",
             "Written by `bench/run_all.py` (do not edit by hand). To regenerate: "
             "`.venv/blender45/bin/python bench/run_all.py` (every benchmark, about a quarter of an hour on 2 cores) "
             "or `bench/run_all.py --only NAME ...` (those benchmarks; the others keep their figures and their "
             "sections here).",
             "The full results go to `build/bench/results.json` (git-ignored, with the logs in `build/bench/logs/`); "
             "`bench/summary.json` keeps the figures README.md and docs/*.md quote, and `bench/readme_table.py` "
             "writes them into those documents from it.", "",
             f"- date: {m['date_utc']}; git commit: {m['git_commit']}; mode: {results['mode']}",
             f"- machine: {m['host']}, {m['cpu_model']}, {m['cpus']} CPUs, {m['os']}",
             f"- load average (1, 5, 15 min) at the start: {m['loadavg_start']}, at the end: {m['loadavg_end']} "
             "(the machine is shared with other engineers' jobs: spreads are run-to-run on a busy machine)",
             f"- pinned benchmarks: CPU {m['pinned_cpu']}, {', '.join(THREAD_VARIABLES)}=1, threadpoolctl 1 thread",
             f"- whole run: {results['seconds'] / 60:.1f} min"]
    for rerun in results.get("reruns", []):
        lines.append(f"- re-run alone afterwards: {', '.join(rerun['benchmarks'])} on {rerun['date_utc']} (commit "
                     f"{rerun['git_commit']}, load {rerun['loadavg_start']} -> {rerun['loadavg_end']})")
    for env, v in m["versions"].items():
        lines.append(f"- `{env}`: " + ", ".join(f"{k} {x}" for k, x in v.items()))
    lines += ["", "Spread: each run is a separate process; a figure is the median over runs of each run's median "
              "(or p95), and \"runs a-b\" gives the lowest and highest run. A pinned benchmark's figures pool every "
              "session on record that timed the same code (`bench/timing_history.json`, listed under each "
              "benchmark): \"N runs in S sessions: a-b\" is the lowest and highest of all those runs. "
              + interval_widths(results), ""]
    kept = sections_of(previous_markdown) if previous_markdown else {}
    for name, b in results["benchmarks"].items():
        lines += kept[name] if b.get("from_summary") and name in kept else bench_markdown(name, b)
    if results.get("not_run"):
        lines += ["## Not run by default", ""]
        lines += [f"- `{name}` (`bench/{script}`): `bench/run_all.py --only {name}`" for name, script in
                  results["not_run"].items()]
    return "\n".join(lines) + "\n"


def sections_of(markdown: str) -> dict[str, list[str]]:
    """RESULTS.md's per-benchmark sections (``## NAME: note`` up to the next heading), by benchmark name."""
    found, name = {}, None
    for line in markdown.splitlines():
        if line.startswith("## "):
            name = line[3:].split(":", 1)[0] if ":" in line else None
            if name:
                found[name] = []
        if name:
            found[name].append(line)
    return found


def interval_widths(results: dict) -> str:
    """How wide the pooled timings' prediction intervals are (a factor either side of the median), by the number of
    sessions pooled (over the benchmarks whose full results are at hand)."""
    by_count: dict[int, list[float]] = {}
    for bench in results["benchmarks"].values():
        for f in ({} if bench.get("from_summary") else bench.get("figures", {})).values():
            if f.get("median_interval") and f["unit"] in TIME_UNITS and f["median_low"] > 0:
                by_count.setdefault(f["sessions"], []).append((f["median_high"] / f["median_low"]) ** 0.5)
    parts = [f"{n} sessions x/÷ {min(w):.1f}-{max(w):.1f}" for n, w in sorted(by_count.items())]
    return (f"The pooled intervals' widths, a factor either side of the median: {'; '.join(parts)}; they narrow as "
            "sessions accumulate." if parts else "")


def bench_markdown(name: str, b: dict) -> list[str]:
    lines = [f"## {name}: {b['note']}", "", f"`{b['command']}` (runs `{' '.join([b['script'], *b['args']])}`)"]
    if b["status"] in ("missing", "no environment"):
        return lines + ["", f"Skipped: {b['status']}.", ""]
    pin = b.get("pinning") or {}
    lines[-1] += (f"; {b['repeats']} run(s) of {', '.join(f'{s:.0f}' for s in b['seconds'])} s; status {b['status']}; "
                  + (f"pinned to CPU {pin.get('affinity')}, thread pools: {'; '.join(pin.get('thread_pools', []))}"
                     if b["one_core"] else f"not pinned (affinity {pin.get('affinity')})"))
    if b.get("pooled"):
        p = b["pooled"]
        lines += ["", f"Pooled over {p['sessions']} session(s) on {p['days']} day(s) of the same code (hash "
                  f"{p['code']}), {p['first']} to {p['last']}."]
    lines += ["", "| figure | value | what it includes |", "|---|---|---|"]
    for key, f in b.get("figures", {}).items():
        lines.append(f"| `{key}` | {figure_text(f)} | {f['what']} |")
    if not b.get("figures"):
        lines.append("| (none handed over: the script only prints; its output follows) | | |")
        lines += ["", "```", *b.get("printed", []), "```"]
    return lines + [""]


# -- comparison of two runs -----------------------------------------------------------------------------
def compare(a_path: Path, b_path: Path) -> int:
    """Print each figure of run B against run A's stated spread; return how many fall outside it."""
    a, b = (json.loads(Path(p).read_text()) for p in (a_path, b_path))
    outside = unpinned = 0
    for label, r in (("A", a), ("B", b)):
        m = r["machine"]
        print(f"{label}: {m['date_utc']}, commit {m['git_commit']}, {r['seconds'] / 60:.1f} min, load average "
              f"{m['loadavg_start']} at the start, {m['loadavg_end']} at the end")
    print("verdict: B's own median (its session alone) within the lowest-highest run of A (A's stated spread: "
          "every run of every session A pooled), else within 5% of A's median, else OUTSIDE")
    for name, bench in a["benchmarks"].items():
        other = b["benchmarks"].get(name, {}).get("figures", {})
        for key, fa in bench.get("figures", {}).items():
            fb = other.get(key)
            fb = fb and fb.get("this_session", fb)
            if fb is None:
                print(f"  {name + '.' + key:<56} only in A")
                continue
            if not bench.get("one_core", True) and fa["unit"] in TIME_UNITS:
                print(f"  {name + '.' + key:<56} A {number(fa['median'])} B {number(fb['median'])} {fa['unit']:<4} "
                      "not compared: a timing of one unpinned run (no stated spread; the docs quote none)")
                unpinned += 1
                continue
            inside = fa["median_low"] <= fb["median"] <= fa["median_high"]
            near = abs(fb["median"] - fa["median"]) <= 0.05 * abs(fa["median"])
            outside += not (inside or near)
            verdict = "within A's runs" if inside else ("within 5%" if near else "OUTSIDE")
            pooled = f" {fa.get('sessions', 1)}s" if fa.get("sessions", 1) > 1 else ""
            print(f"  {name + '.' + key:<56} A {number(fa['median'])} "
                  f"({number(fa['median_low'])}-{number(fa['median_high'])}{pooled}) "
                  f"B {number(fb['median'])} {fa['unit']:<4} {verdict}")
    print(f"{outside} figure(s) outside both A's spread and 5%; {unpinned} unpinned one-run timing(s) not compared")
    return outside


def compare_to_markdown(a_path: Path, b_path: Path, markdown: Path | None) -> int:
    """:func:`compare`, its printout also written as ``markdown`` (when given) with the command that made it."""
    import contextlib
    import io

    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        outside = compare(a_path, b_path)
    print(printed.getvalue(), end="")
    if markdown:
        markdown.write_text(
            "# Reproduction: a second run against the first\n\n"
            f"Made by `bench/run_all.py --compare {a_path} {b_path} --markdown {markdown}` (do not edit by hand): "
            "each figure of run B, its own session's median, against run A's stated spread on the same machine "
            "(for a pinned benchmark: the lowest and highest run of every session of the same code A pooled, "
            "`bench/timing_history.json`; \"Ns\" after the range says how many sessions).\n\n"
            f"```\n{printed.getvalue()}```\n")
    return outside


# -- main -----------------------------------------------------------------------------------------------
def selected(only: list[str] | None) -> list[Benchmark]:
    everything = list(BENCHMARKS) + discovered_extra()
    extra = {name: Benchmark(name, script, repeats=1) for name, script in NOT_BY_DEFAULT.items()}
    if not only:
        return everything
    by_name = {b.name: b for b in everything} | extra
    unknown = [n for n in only if n not in by_name]
    if unknown:
        sys.exit(f"unknown benchmark(s) {unknown}; known: {sorted(by_name)}")
    return [by_name[n] for n in only]


def merge_previous(results: dict, path: Path, fallback: Path | None = None) -> dict:
    """With --only, re-run benchmarks replace theirs in the previous results (``path``; where it is absent, the
    committed summary ``fallback``, whose entries are marked ``from_summary``), which keep their machine and mode;
    each re-run is listed (date, commit, load) and its benchmarks say so in their note."""
    source = path if path.exists() else fallback
    if source is None or not source.exists():
        return results
    previous = json.loads(source.read_text())
    if source != path:
        for entry in previous["benchmarks"].values():
            entry["from_summary"] = True
    m = results["machine"]
    stamp = f" [re-run alone on {m['date_utc']}, commit {m['git_commit']}, load {m['loadavg_start']}]"
    for name, entry in results["benchmarks"].items():
        previous["benchmarks"][name] = {**entry, "note": entry["note"] + stamp}
    previous.setdefault("reruns", []).append({"benchmarks": list(results["benchmarks"]), "date_utc": m["date_utc"],
                                              "git_commit": m["git_commit"], "loadavg_start": m["loadavg_start"],
                                              "loadavg_end": m["loadavg_end"], "seconds": results["seconds"]})
    return previous


def record_and_pool(results: dict, path: Path) -> None:
    """Append this session's pinned figures to the timing history at ``path``, then restate them over it."""
    import timing_history

    history = timing_history.load(path)
    for record in timing_history.session_records(results):
        timing_history.append(history, record)
    timing_history.save(history, path)
    timing_history.pool(results, history)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run these benchmarks only (see --list)")
    parser.add_argument("--quick", action="store_true", help="one run each, shorter arguments (development)")
    parser.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)), help="the CPU pinned runs use")
    parser.add_argument("--out", type=Path, help="full results to write, RESULTS.md beside it (default "
                        "build/bench/results.json with bench/RESULTS.md and bench/summary.json; with --quick "
                        "build/bench_quick/results.json, never the figures of record)")
    parser.add_argument("--no-readme", action="store_true",
                        help="do not rewrite bench/summary.json and the documents' generated blocks")
    parser.add_argument("--no-history", action="store_true", help="do not record this session in, nor pool it with, "
                        "bench/timing_history.json (trying a benchmark out)")
    parser.add_argument("--history", type=Path, default=BENCH / "timing_history.json",
                        help="the timing history to record in and pool over")
    parser.add_argument("--list", action="store_true")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"))
    parser.add_argument("--markdown", type=Path, help="with --compare: also write the comparison there "
                        "(bench/REPRODUCTION.md)")
    args = parser.parse_args(argv)
    if args.compare:
        return 1 if compare_to_markdown(*args.compare, args.markdown) else 0
    args.out = args.out or (QUICK_JSON if args.quick else FULL_JSON)
    of_record = args.out.resolve() == FULL_JSON
    benches = selected(args.only)
    if args.list:
        for b in benches:
            print(f"{b.name:<24} bench/{b.script:<28} {'present' if (BENCH / b.script).exists() else 'missing'}  "
                  f"{b.note}")
        return 0
    logs = args.out.parent / "logs"
    logs.mkdir(parents=True, exist_ok=True)        # under build/: git-ignored
    start = time.perf_counter()
    results = {"mode": "quick" if args.quick else "full",
               "machine": machine({interpreter(b) for b in benches if interpreter(b).exists()}, args.cpu),
               "benchmarks": {}}
    for bench in benches:
        results["benchmarks"][bench.name] = run_benchmark(bench, args.quick, args.cpu, logs)
    results["machine"]["loadavg_end"] = loadavg()
    results["seconds"] = round(time.perf_counter() - start, 1)
    results["not_run"] = {} if args.only else NOT_BY_DEFAULT
    if not args.quick and not args.no_history:
        record_and_pool(results, args.history)
    if args.only:
        results = merge_previous(results, args.out, SUMMARY_JSON if of_record else None)
    args.out.write_text(json.dumps(results, indent=1) + "\n")
    markdown = RESULTS_MD if of_record else (
        args.out.with_name("RESULTS.md") if args.out.name == "results.json" else args.out.with_suffix(".md"))
    markdown.write_text(results_markdown(results, markdown.read_text() if markdown.exists() else ""))
    print(f"wrote {args.out} and {markdown.relative_to(ROOT) if markdown.is_relative_to(ROOT) else markdown} "
          f"({results['seconds'] / 60:.1f} min)")
    if not args.no_readme and of_record:
        import readme_table

        readme_table.update(results)
        print("bench/summary.json and the documents' generated blocks rewritten from it")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(BENCH))
    sys.exit(main())
