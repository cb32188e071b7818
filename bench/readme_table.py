"""The README's measured figures, generated from bench/results.json (written by bench/run_all.py).

    python bench/readme_table.py            # rewrite every generated block in README.md
    python bench/readme_table.py --check    # exit 1 if a block differs from what results.json gives
    python bench/readme_table.py --print    # print the blocks

Every figure in a block is read from results.json and names the run_all command that makes it, so a
figure and its command cannot drift apart. ``tests/core/test_bench_table.py`` checks the README against
this generator. The performance block ("Measured here") is made here; the others by the modules in
``bench/sections/`` (one per part of the README, found by file name).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
RESULTS = ROOT / "bench" / "results.json"
SECTIONS = ROOT / "bench" / "sections"
SIZES = ("4k", "17k", "50k", "70k")


from sections.format import Missing, command, figure, fps, num, runs, timing  # noqa: E402,F401


class Table:
    """Looks figures up in one results.json; each row method returns (what, figure, command)."""

    def __init__(self, results: dict):
        self.r = results

    def f(self, bench: str, key: str) -> dict:
        return figure(self.r, bench, key)

    def command(self, bench: str) -> str:
        return command(self.r, bench)

    def row(self, what: str, text: str, *benches: str) -> str:
        return f"| {what} | {text} | {', '.join(self.command(b) for b in benches)} |"

    def main_rows(self) -> list[str]:
        """The first table: one row per claim; a claim whose figures are missing says so."""
        rows = []
        for what, benches, make in self.claims():
            try:
                rows.append(self.row(what, make(), *benches))
            except Missing as exc:
                rows.append(self.row(what, f"not in this run ({exc.args[0]} missing)", *benches))
        return rows

    def setup_heads(self) -> list[str]:
        figures = self.r["benchmarks"].get("setup", {}).get("figures", {})
        return [k.removesuffix("_vertices") for k in figures if k.endswith("_vertices")]

    def setup_text(self) -> str:
        parts = []
        for k in self.setup_heads():
            n = self.f("setup", f"{k}_vertices")["median"]
            t = self.r["benchmarks"]["setup"]["figures"].get(f"{k}_seconds")
            parts.append(f"{k} ({n:.0f} vertices) {runs(t) + ' s' if t else 'failed'}")
        if not parts:
            raise Missing("setup.default_seconds")
        return "; ".join(parts)

    def claims(self) -> list[tuple]:
        """(what the claim includes, its benchmarks, a function giving the figure's text)."""
        f = self.f
        return [
            ("analysis per frame while tracking, 640x480, one core pinned, calibrated as by default (two FaceMesh "
             "crops, features, visibility, expression network, pose-compensated SVC, filter)", ("speed",),
             lambda: f"{timing(f('speed', 'calibrated_with_network_ms'))} "
                     f"({fps(f('speed', 'calibrated_with_network_ms'))})"),
            ("... calibrated on the geometry alone (`calibrate --geometry-only`, no network)", ("speed",),
             lambda: f"{timing(f('speed', 'calibrated_ms'))} ({fps(f('speed', 'calibrated_ms'))})"),
            ("... uncalibrated (the expression network classifies)", ("speed",),
             lambda: f"{timing(f('speed', 'uncalibrated_ms'))} ({fps(f('speed', 'uncalibrated_ms'))})"),
            ("... one FaceMesh crop a frame (*Precise Landmarks* off, `--one-crop`): uncalibrated / calibrated",
             ("speed",), lambda: f"{runs(f('speed', 'uncalibrated_one_crop_ms'))} / "
                                 f"{runs(f('speed', 'calibrated_one_crop_ms'))} ms median"),
            ("... one crop and the network on every other frame (*Fast Expression Network* on, `--one-crop "
             "--network-every 2`), uncalibrated; per frame as the mean of each pair", ("speed",),
             lambda: f"{timing(f('speed', 'uncalibrated_fast_ms'))} ({fps(f('speed', 'uncalibrated_fast_ms'))})"),
            ("person-independent expression, 197 in-the-wild photos of ~190 people (the network; FACS rules)",
             ("photos",), lambda: f"balanced accuracy {runs(f('photos', 'network_muxspace'), digits=3)} "
                                  f"(rules: {runs(f('photos', 'rules_muxspace'), digits=3)})"),
            ("per-user expression, held-out half of each video, raw per frame (geometry and network, the default; "
             "the geometry alone): smile / crying-laughing", ("videos",),
             lambda: f"{runs(f('videos', 'smile_neutral_halves_with_network'), digits=3)} / "
                     f"{runs(f('videos', 'sad_to_happy_halves_with_network'), digits=3)} balanced accuracy "
                     f"({runs(f('videos', 'smile_neutral_halves_geometry'), digits=3)} / "
                     f"{runs(f('videos', 'sad_to_happy_halves_geometry'), digits=3)})"),
            ("per-user expression on avatar renders, calibrated and tested within one session (one light, pose "
             "±20°, intensity 60–100%), draw 0, its Workbench session (50 test renders); calibrated on small turns, "
             "tested on large",
             ("avatar_sessions", "avatar_sessions_geometry"),
             lambda: f"{runs(f('avatar_sessions', 'seed0_alternate'), digits=3)}; "
                     f"{runs(f('avatar_sessions', 'seed0_small_to_large_turns'), digits=3)} (the geometry alone: "
                     f"{runs(f('avatar_sessions_geometry', 'seed0_alternate_geometry'), digits=3)}; "
                     f"{runs(f('avatar_sessions_geometry', 'seed0_small_to_large_turns_geometry'), digits=3)})"),
            ("per frame in the bpy module, the default avatar and its default accessories, one core: driver step + "
             "apply + depsgraph evaluation of the face and every accessory", ("animation",),
             lambda: f"{timing(f('animation', 'frame_ms'))}, of which the depsgraph "
                     f"{runs(f('animation', 'depsgraph_ms'))} ms median"),
            ("bake of the 640x360 sample (472 frames: decode, analysis, driver, keys), uncalibrated, one core",
             ("animation",), lambda: f"{runs(f('animation', 'bake_fps_mirror0'), digits=0)} video frames/s"),
            ("Avatar Set-up (face render, landmarks, 100 handles ray-cast, basis, keys), one core, on the default "
             "head, heads made from it by `bench/setup_speed.py` and the foreign heads of `tests/heads/foreign.py`",
             ("setup",), self.setup_text),
            ("face-visibility confidence (hand over the face), 640x360: hand frames flagged / free frames "
             "flagged (crying-laughing video); cost per frame, one core", ("occlusion",),
             lambda: f"{100 * f('occlusion', 'hand_frames_flagged')['median']:.1f}% / "
                     f"{100 * f('occlusion', 'free_frames_flagged_sad')['median']:.1f}%; "
                     f"{timing(f('occlusion', 'update_ms'))}"),
        ]

    def deform_rows(self) -> list[str]:
        f = self.f
        rows = []
        for s in SIZES:
            if f"{s}_frame_ms" not in self.r["benchmarks"].get("deform", {}).get("figures", {}):
                continue
            ratio = lambda k: f"{runs(f('deform', f'{s}_ratio_{k}'))}x"   # noqa: E731
            rows.append(
                f"| {f('deform', f'{s}_vertices')['median']:.0f} | {runs(f('deform', f'{s}_setup_s'))} s "
                f"| {runs(f('deform', f'{s}_frame_ms'))} ms | {runs(f('deform', f'{s}_floor_ms'))} ms "
                f"| {ratio('igl_W')} / {ratio('igl_W32')} | {ratio('resolve')} "
                f"| {runs(f('deform', f'{s}_blender_ours_frame_ms'))} ms | {ratio('laplacian')} | {ratio('surface')} |")
        return rows

    def deform_table(self) -> list[str]:
        bw = self.f("deform", "read_bandwidth_GBps")
        return [
            f"Deformation basis, 100 handles, one core pinned (`{self.r['benchmarks']['deform']['command']}`; meshes "
            "made by code from the MakeHuman head; ks = 0 so libigl solves the same problem). Ratios are the other "
            "method's time over ours in the same run (>1: ours is faster). The floor is the bytes of B over the "
            f"measured single-core read bandwidth ({runs(bw)} GB/s). libigl with `W` precomputed does the same "
            "product as `B · u_H`, so in float32 its speed should match ours (a ratio near 1); libigl's own float64 "
            "`W` reads twice the bytes. Laplacian Deform solves another, soft-constrained problem; Surface Deform binds the mesh to "
            "its own coarse cut (it follows a cage, it does not solve the handles' problem).", "",
            "| vertices | set-up (ours) | `B · u_H` (ours) | bandwidth floor | libigl `W · u`, float64 / float32 "
            "| re-solve from scratch (`igl.harmonic`) | ours in Blender: product + key write + depsgraph "
            "| Laplacian Deform after bind, depsgraph | Surface Deform after bind, depsgraph |",
            "|---|---|---|---|---|---|---|---|---|", *self.deform_rows()]

    def follow_rows(self) -> list[str]:
        f, rows = self.f, []
        for name in ("eyebrow001", "short02"):
            if f"{name}_ours_ms" not in self.r["benchmarks"].get("follow", {}).get("figures", {}):
                continue
            rows.append(self.row(
                f"accessory following the face (MakeHuman's {name} on the 4.3k head cut, face units applied), one "
                "core: ours, the composed map `B_acc S B` from the handles (live mode) / ours `B_acc S u` / Surface "
                "Deform after bind (depsgraph); mean error against MakeHuman's own fit, ours / Surface Deform",
                f"{runs(f('follow', f'{name}_composed_ms'), digits=3)} / {runs(f('follow', f'{name}_ours_ms'), digits=3)}"
                f" / {runs(f('follow', f'{name}_surface_ms'))} ms; "
                f"{runs(f('follow', f'{name}_ours_error_mean'), digits=4)} / "
                f"{runs(f('follow', f'{name}_surface_error_mean'), digits=4)} dm", "follow"))
        return rows

    def real_blender_table(self) -> list[str]:
        f = lambda k: self.f("real_blender", k)["median"]   # noqa: E731
        what = self.f("real_blender", "visible_fps")["what"]
        source = what.split("; ")[-1]
        return [
            f"In the real Blender, **not measured by run_all** but read from the last real-Blender scenario run "
            f"(`{self.r['benchmarks']['real_blender']['command']}` reads `build/real_blender/report.json`; "
            f"`bench/real_blender.py --run` makes it, root needed): {source}, window 1600x1000, 2 cores, the "
            "analysis worker on the same cores; one scenario run, so no spread.", "",
            "| what | 3D view visible | 3D view hidden (a Text Editor in its place) |", "|---|---|---|",
            f"| live mode: avatar updates applied per second | {f('visible_fps'):.1f} fps | {f('hidden_fps'):.1f} fps |",
            f"| capture-to-mesh latency, median / p95 | {f('visible_latency_median'):.0f} / "
            f"{f('visible_latency_p95'):.0f} ms | {f('hidden_latency_median'):.0f} / {f('hidden_latency_p95'):.0f} ms |",
            f"| main-thread time per live tick (our work, without Blender's depsgraph and redraw), median / p95 "
            f"| {f('visible_tick_median'):.1f} / {f('visible_tick_p95'):.1f} ms "
            f"| {f('hidden_tick_median'):.1f} / {f('hidden_tick_p95'):.1f} ms |",
            f"| Blender's event-loop gap (tick, depsgraph, redraws: the UI unresponsive at a stretch), median / p95 "
            f"| {f('visible_loop_gap_median'):.0f} / {f('visible_loop_gap_p95'):.0f} ms "
            f"| {f('hidden_loop_gap_median'):.0f} / {f('hidden_loop_gap_p95'):.0f} ms |",
            "| redraws per second: 3D view, sidebar, Properties, Outliner | "
            + " | ".join(", ".join(f"{f(f'{v}_redraws_{a}'):.1f}" for a in ("view3d", "sidebar", "properties", "outliner"))
                         for v in ("visible", "hidden")) + " |",
            f"| modal bake of the 472-frame sample, click to keys (models and basis included) "
            f"| {f('bake_seconds'):.1f} s = {472 / f('bake_seconds'):.0f} frames/s | |",
            f"| install the zip / Avatar Set-up / Add Default Accessories / Apply Templates "
            f"| {f('install_seconds'):.1f} / {f('setup_avatar_seconds'):.1f} / "
            f"{f('add_default_accessories_seconds'):.1f} / {f('apply_templates_seconds'):.1f} s | |"]


def performance(results: dict) -> list[str]:
    """The "Measured here" block: the timing claims, the deformation anchors, the real Blender."""
    t = Table(results)
    m = results["machine"]
    return [
             f"Made by `bench/run_all.py` on {m['date_utc']} (commit {m['git_commit'].split()[0]}, {m['cpu_model']}, "
             f"{m['cpus']} cores shared with other jobs: load average {m['loadavg_start'][0]:.1f} at the start, "
             f"{m['loadavg_end'][0]:.1f} at the end; the whole run took {results['seconds'] / 60:.0f} min). A figure is the median over separate runs, with the lowest "
             "and highest run where there were several; `bench/RESULTS.md` has every figure, the versions and "
             "what each includes. \"One core\": the benchmark ran pinned to one CPU (`sched_setaffinity`), "
             "with BLAS and OpenMP on one thread. " + pooling(results) + reruns(results), "",
             "| what | figure | command |", "|---|---|---|", *t.main_rows(), *t.follow_rows(), "",
             *section(t.deform_table, "deform"), "", *section(t.real_blender_table, "real_blender")]


def pooling(results: dict) -> str:
    """What a pinned timing's spread covers: the sessions on record of the same code, or one session."""
    pooled = [b["pooled"] for b in results["benchmarks"].values() if b.get("pooled")]
    if not pooled:
        return ("Spreads are between the runs of one session: at another load the same machine moves the timings "
                "further, so compare a ratio, measured in one process, rather than two timings.")
    sessions = sorted({p["sessions"] for p in pooled})
    days = max(p["days"] for p in pooled)
    count = f"{sessions[0]}" if len(sessions) == 1 else f"{sessions[0]}-{sessions[-1]}"
    on = "one day" if days == 1 else f"up to {days} days"
    return (f"A pinned timing pools every session on record that timed the same code ({count} sessions on {on}, "
            f"{min(p['first'] for p in pooled)} to {max(p['last'] for p in pooled)}; "
            "`bench/timing_history.json`): the figure is the median of all their runs, and its range \"(a-b)\" a "
            "95% prediction interval for another session's median (a t interval on the logarithms of the "
            "sessions' medians, never narrower than the runs seen; `bench/timing_history.py`). One sitting's "
            "lowest and highest run understated the next day on this shared machine. " + widths(results) +
            "They narrow as sessions accumulate. "
            "`bench/REPRODUCTION.md` checks a later session against these ranges. A ratio, measured in one "
            "process, moves less than a timing.")


def widths(results: dict) -> str:
    """How wide the pooled timings' intervals are (a factor either side of the median), by session count."""
    by_count: dict[int, list[float]] = {}
    for bench in results["benchmarks"].values():
        for f in bench.get("figures", {}).values():
            if f.get("median_interval") and f["unit"] in ("ms", "s") and f["median_low"] > 0:
                by_count.setdefault(f["sessions"], []).append((f["median_high"] / f["median_low"]) ** 0.5)
    parts = [f"{n} sessions x/÷ {min(w):.1f}-{max(w):.1f}" for n, w in sorted(by_count.items())]
    return f"The intervals' widths, a factor either side: {'; '.join(parts)}. " if parts else ""


def reruns(results: dict) -> str:
    """A sentence naming benchmarks re-run alone after the full run, if any: each at its latest re-run (the
    figures in the table are that run's)."""
    runs = results.get("reruns", [])
    latest = {name: i for i, r in enumerate(runs) for name in r["benchmarks"]}
    done = [f"{', '.join(names)} ({r['date_utc']})" for i, r in enumerate(runs)
            if (names := [n for n in r["benchmarks"] if latest[n] == i])]
    return f" Re-run alone afterwards: {'; '.join(done)}." if done else ""


def section(make, bench: str) -> list[str]:
    """``make()``'s lines, or one line saying the benchmark's figures are not in this run."""
    try:
        return make()
    except Missing as exc:
        return [f"(The `{bench}` table: not in this run, {exc.args[0]} missing; `bench/run_all.py --only {bench}`.)"]


def begin_marker(name: str) -> str:
    return f"<!-- bench:{name}:begin (generated by bench/readme_table.py from bench/results.json; do not edit) -->"


def end_marker(name: str) -> str:
    return f"<!-- bench:{name}:end -->"


def inline_begin(name: str) -> str:
    return f"<!-- bench:{name} -->"


def inline_end(name: str) -> str:
    return f"<!-- /bench:{name} -->"


def _modules():
    import importlib

    for path in sorted(SECTIONS.glob("*.py")):
        if path.stem not in ("__init__", "format"):
            yield path, importlib.import_module(f"sections.{path.stem}")


def blocks() -> dict:
    """Every block's renderer by name: the performance block here, and each ``bench/sections/*.py``'s BLOCKS."""
    found = {"performance": performance}
    for path, module in _modules():
        clash = set(found) & set(getattr(module, "BLOCKS", {}))
        assert not clash, f"block names {clash} defined twice (bench/sections/{path.name})"
        found.update(getattr(module, "BLOCKS", {}))
    return found


def inlines() -> dict:
    """Every inline figure's renderer by name (``INLINE = {name: function(results) -> str}`` in a section module):
    a figure inside a sentence, held in the README as ``<!-- bench:NAME -->text<!-- /bench:NAME -->``."""
    found = {}
    for path, module in _modules():
        clash = (set(found) | set(blocks())) & set(getattr(module, "INLINE", {}))
        assert not clash, f"inline names {clash} defined twice (bench/sections/{path.name})"
        found.update(getattr(module, "INLINE", {}))
    return found


def render(name: str, results: dict) -> str:
    """Block (or inline figure) ``name`` with its markers, as the README should hold it."""
    inline = name in inlines()
    try:
        body = inlines()[name](results) if inline else "\n".join(blocks()[name](results))
    except Missing as exc:            # say so rather than keep an old number
        bench = exc.args[0].split(".")[0]
        body = f"(not in this run: {exc.args[0]} missing; `bench/run_all.py --only {bench}` measures it)"
    if inline:
        return inline_begin(name) + body + inline_end(name)
    return "\n".join([begin_marker(name), body, end_marker(name)])


def block(results: dict) -> str:
    """The performance block with its markers (the README's "Measured here")."""
    return render("performance", results)


def names_in(text: str) -> list[str]:
    """The blocks and inline figures the README holds, in order."""
    import re

    return re.findall(r"<!-- bench:([\w.-]+)(?::begin| -->)", text)


def current(text: str, name: str) -> str:
    begin, end = (inline_begin(name), inline_end(name)) if f"<!-- bench:{name} -->" in text else \
        (begin_marker(name), end_marker(name))
    start = text.index(begin)
    return text[start:text.index(end, start) + len(end)]


def current_block(text: str) -> str:
    return current(text, "performance")


def rewrite(text: str, results: dict) -> str:
    """``text`` with every block it holds generated anew; a name no module renders is an error."""
    known = blocks() | inlines()
    for name in names_in(text):
        if name not in known:
            raise KeyError(f"README block {name!r} has no renderer in bench/readme_table.py or bench/sections/")
        old = current(text, name)
        text = text.replace(old, render(name, results))
    return text


def stale(text: str, results: dict) -> list[str]:
    """The names of the README's blocks that differ from what results.json gives."""
    return [n for n in names_in(text) if current(text, n) != render(n, results)]


def load(path: Path = RESULTS) -> dict:
    return json.loads(path.read_text())


def write(results: dict, readme: Path = README) -> None:
    readme.write_text(rewrite(readme.read_text(), results))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true")
    parser.add_argument("--print", action="store_true")
    parser.add_argument("--results", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    results = load(args.results)
    if args.print:
        print("\n\n".join(render(n, results) for n in names_in(README.read_text())))
    elif args.check:
        differ = stale(README.read_text(), results)
        print(f"README blocks differ from results.json: {differ}; run bench/readme_table.py" if differ
              else "README blocks match results.json")
        return 1 if differ else 0
    else:
        write(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
