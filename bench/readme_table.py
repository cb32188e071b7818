"""The measured figures in README.md and docs/*.md, generated from bench/summary.json.

    python bench/readme_table.py            # rewrite every generated block in README.md and docs/*.md
    python bench/readme_table.py --check    # exit 1 if a block differs from what summary.json gives
    python bench/readme_table.py --print    # print the blocks
    python bench/readme_table.py --from build/bench/results.json   # summarise a full run, then rewrite

A block sits in one document between ``<!-- bench:NAME:begin ... -->`` and ``<!-- bench:NAME:end -->``, or
inside a sentence as ``<!-- bench:NAME -->text<!-- /bench:NAME -->``; each name appears once over all the
documents, in whichever one its text belongs to. Every figure in a block is read from the results and names
the run_all command that makes it, so a figure and its command cannot drift apart.
``tests/core/test_bench_table.py`` checks the documents against this generator.

``bench/run_all.py`` writes a run's full results to build/bench/results.json (git-ignored) and calls
:func:`update`, which keeps in ``bench/summary.json`` (committed) only the figures the documents quote: the
ones their renderers read (:func:`summarise`), each without its per-run samples. The documents are then
rendered from that summary, which renders them exactly as the full results do.

The performance blocks (``performance``, ``readme_figures``) are made here; the others by the modules in
``bench/sections/`` (found by file name).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"
SUMMARY = ROOT / "bench" / "summary.json"
FULL = ROOT / "build" / "bench" / "results.json"
SECTIONS = ROOT / "bench" / "sections"
SIZES = ("4k", "17k", "50k", "70k")


from sections.format import Missing, command, figure, fps, num, runs, timing  # noqa: E402,F401


class Table:
    """Looks figures up in one set of results; each row method returns (what, figure, command)."""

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
            *wrapped(
                f"Deformation basis, 100 handles, one core pinned (`{self.r['benchmarks']['deform']['command']}`; "
                "meshes made by code from the MakeHuman head; ks = 0 so libigl solves the same problem). Ratios are "
                "the other method's time over ours in the same run (>1: ours is faster). The floor is the bytes of B "
                f"over the measured single-core read bandwidth ({runs(bw)} GB/s). libigl with `W` precomputed does "
                "the same product as `B · u_H`, so in float32 its speed should match ours (a ratio near 1); libigl's "
                "own float64 `W` reads twice the bytes. Laplacian Deform solves another, soft-constrained problem; "
                "Surface Deform binds the mesh to its own coarse cut (it follows a cage, it does not solve the "
                "handles' problem)."), "",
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
            *wrapped(
                f"In the real Blender, **not measured by run_all** but read from the last real-Blender scenario run "
                f"(`{self.r['benchmarks']['real_blender']['command']}` reads `build/real_blender/report.json`; "
                f"`bench/real_blender.py --run` makes it, root needed): {source}, window 1600x1000, 2 cores, the "
                "analysis worker on the same cores; one scenario run, so no spread."), "",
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


def wrapped(text: str, width: int = 110) -> list[str]:
    """A generated paragraph as lines of at most ``width`` characters (the documents' prose limit is 120)."""
    return textwrap.wrap(text, width, break_long_words=False, break_on_hyphens=False)


def performance(results: dict) -> list[str]:
    """docs/performance.md's block: the timing claims, the deformation anchors, the real Blender."""
    t = Table(results)
    m = results["machine"]
    later = " (some benchmarks were re-run alone later: `bench/RESULTS.md` says when)" if results.get("reruns") else ""
    return [
        *wrapped(f"Made by `bench/run_all.py` on {m['date_utc']}{later}: {m['cpu_model']}, {m['cpus']} cores shared "
                 f"with other jobs, the whole run {results['seconds'] / 60:.0f} min. A figure is the median over "
                 "separate runs, with the lowest and highest run where there were several; `bench/RESULTS.md` has "
                 "every figure, the versions and what each includes. \"One core\": the benchmark ran pinned to one "
                 "CPU (`sched_setaffinity`), with BLAS and OpenMP on one thread. " + pooling(results)),
        "", "| what | figure | command |", "|---|---|---|", *t.main_rows(), *t.follow_rows(), "",
        *section(t.deform_table, "deform"), "", *section(t.real_blender_table, "real_blender")]


def pooling(results: dict) -> str:
    """What a pinned timing's spread covers: the sessions on record of the same code, or one session."""
    if not any(b.get("pooled") for b in results["benchmarks"].values()):
        return ("Spreads are between the runs of one session: at another load the same machine moves the timings "
                "further, so compare a ratio, measured in one process, rather than two timings.")
    return ("A pinned timing pools every session on record that timed the same code (`bench/timing_history.json`): "
            "the figure is the median of all their runs, and its range \"(a-b)\" a 95% prediction interval for "
            "another session's median (`bench/timing_history.py`). A ratio, measured in one process, moves less "
            "than a timing.")


def readme_figures(results: dict) -> list[str]:
    """The README's one table: a few headline figures, each linking the page that tells the whole story."""
    f = lambda bench, key: figure(results, bench, key)          # noqa: E731
    v = lambda bench, key: f(bench, key)["median"]              # noqa: E731
    rows = [
        ("analysis of a tracked frame, calibrated as by default, one core (without the eyes' network)",
         lambda: f"{runs(f('speed', 'calibrated_with_network_ms'))} ms median "
                 f"({fps(f('speed', 'calibrated_with_network_ms'))})", "performance.md"),
        ("live mode in a real Blender 4.3 without a GPU: avatar updates a second, 3D view hidden / visible",
         lambda: f"{v('real_blender', 'hidden_fps'):.0f} / {v('real_blender', 'visible_fps'):.1f} fps, latency "
                 f"{v('real_blender', 'hidden_latency_median'):.0f} / {v('real_blender', 'visible_latency_median'):.0f}"
                 " ms", "performance.md"),
        ("bake of the 472-frame sample video, one core",
         lambda: f"{runs(f('animation', 'bake_fps_mirror0'), digits=0)} frames/s", "performance.md"),
        ("Avatar Set-up on the default head (4,328 vertices), one core",
         lambda: f"{runs(f('setup', 'default_seconds'))} s", "performance.md"),
        ("expression without calibration, 197 in-the-wild photos of ~190 people (balanced accuracy)",
         lambda: f"{v('recognition_photos', 'network_one_crop_muxspace'):.3f}", "recognition.md"),
        ("expression with a per-user calibration, held-out half of each sample video (balanced accuracy)",
         lambda: f"{v('videos', 'smile_neutral_halves_with_network'):.3f} / "
                 f"{v('videos', 'sad_to_happy_halves_with_network'):.3f}", "recognition.md"),
        ("the avatar's own expression keys, rendered and read back by the expression network",
         lambda: f"{v('expression_legibility', 'net_full_hits'):.0f} of "
                 f"{v('expression_legibility', 'net_full_renders'):.0f} renders", "expressions.md"),
        ("an accessory (MakeHuman's short02 hair) following the face: time a frame, mean error",
         lambda: f"{runs(f('follow', 'short02_composed_ms'), digits=3)} ms, "
                 f"{100 * v('follow', 'short02_ours_error_mean'):.2f} mm", "performance.md"),
    ]
    lines = ["| what (2 shared cores, no GPU) | figure | details |", "|---|---|---|"]
    for what, make, page in rows:
        try:
            text = make()
        except Missing as exc:
            text = f"not in this run ({exc.args[0]} missing)"
        lines.append(f"| {what} | {text} | [docs/{page}](docs/{page}) |")
    return lines


def section(make, bench: str) -> list[str]:
    """``make()``'s lines, or one line saying the benchmark's figures are not in this run."""
    try:
        return make()
    except Missing as exc:
        return [f"(The `{bench}` table: not in this run, {exc.args[0]} missing; `bench/run_all.py --only {bench}`.)"]


def begin_marker(name: str) -> str:
    return f"<!-- bench:{name}:begin (generated by bench/readme_table.py from bench/summary.json; do not edit) -->"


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
    """Every block's renderer by name: the performance blocks here, and each ``bench/sections/*.py``'s BLOCKS."""
    found = {"performance": performance, "readme_figures": readme_figures}
    for path, module in _modules():
        clash = set(found) & set(getattr(module, "BLOCKS", {}))
        assert not clash, f"block names {clash} defined twice (bench/sections/{path.name})"
        found.update(getattr(module, "BLOCKS", {}))
    return found


def inlines() -> dict:
    """Every inline figure's renderer by name (``INLINE = {name: function(results) -> str}`` in a section module):
    a figure inside a sentence, held in a document as ``<!-- bench:NAME -->text<!-- /bench:NAME -->``."""
    found = {}
    for path, module in _modules():
        clash = (set(found) | set(blocks())) & set(getattr(module, "INLINE", {}))
        assert not clash, f"inline names {clash} defined twice (bench/sections/{path.name})"
        found.update(getattr(module, "INLINE", {}))
    return found


#: an inline figure longer than this is broken into lines (it starts a line in its document)
INLINE_WIDTH = 96


def render(name: str, results: dict) -> str:
    """Block (or inline figure) ``name`` with its markers, as its document should hold it."""
    inline = name in inlines()
    try:
        body = inlines()[name](results) if inline else "\n".join(blocks()[name](results))
    except Missing as exc:            # say so rather than keep an old number
        bench = exc.args[0].split(".")[0]
        body = f"(not in this run: {exc.args[0]} missing; `bench/run_all.py --only {bench}` measures it)"
    if inline:
        if len(body) > INLINE_WIDTH:
            body = "\n".join(wrapped(body, INLINE_WIDTH))
        return inline_begin(name) + body + inline_end(name)
    return "\n".join([begin_marker(name), body, end_marker(name)])


def block(results: dict) -> str:
    """The performance block with its markers (docs/performance.md)."""
    return render("performance", results)


def documents() -> list[Path]:
    """The documents that may hold generated blocks: README.md and every docs/*.md."""
    return [README, *sorted(DOCS.glob("*.md"))]


def names_in(text: str) -> list[str]:
    """The blocks and inline figures a document holds, in order."""
    return re.findall(r"<!-- bench:([\w.-]+)(?::begin| -->)", text)


def placement() -> dict[str, list[Path]]:
    """Each block or inline name found in the documents -> the documents holding it (one, when all is well)."""
    found: dict[str, list[Path]] = {}
    for path in documents():
        for name in names_in(path.read_text()):
            found.setdefault(name, []).append(path)
    return found


def current(text: str, name: str) -> str:
    begin, end = (inline_begin(name), inline_end(name)) if f"<!-- bench:{name} -->" in text else \
        (begin_marker(name), end_marker(name))
    start = text.index(begin)
    return text[start:text.index(end, start) + len(end)]


def rewrite(text: str, results: dict) -> str:
    """``text`` with every block it holds generated anew; a name no module renders is an error."""
    known = blocks() | inlines()
    for name in names_in(text):
        if name not in known:
            raise KeyError(f"block {name!r} has no renderer in bench/readme_table.py or bench/sections/")
        text = text.replace(current(text, name), render(name, results))
    return text


def stale(text: str, results: dict) -> list[str]:
    """The names of a document's blocks that differ from what the results give."""
    return [n for n in names_in(text) if current(text, n) != render(n, results)]


def stale_documents(results: dict) -> dict[str, list[str]]:
    """Each document (path relative to the project) whose blocks differ from the results -> those blocks."""
    out = {}
    for path in documents():
        if names := stale(path.read_text(), results):
            out[str(path.relative_to(ROOT))] = names
    return out


# -- the committed summary ------------------------------------------------------------------------------
#: what a benchmark's entry keeps besides its quoted figures
BENCH_FIELDS = ("script", "args", "repeats", "one_core", "note", "command", "status", "seconds", "pooled")
#: what a quoted figure always keeps besides the fields the renderers read (what each figure includes is in
#: bench/RESULTS.md, which run_all writes from the full results)
FIGURE_FIELDS = ("unit",)


class _Reads(dict):
    """A dict that remembers which of its keys a renderer read (by key, ``get`` or ``in``)."""

    def __init__(self, items: dict):
        super().__init__(items)
        self.read: set[str] = set()

    def _saw(self, key) -> bool:
        found = super().__contains__(key)
        if found:
            self.read.add(key)
        return found

    def __getitem__(self, key):
        self._saw(key)
        return super().__getitem__(key)

    def get(self, key, default=None):
        return super().get(key, default) if self._saw(key) else default

    def __contains__(self, key) -> bool:
        return self._saw(key)

    def values(self):
        raise TypeError("a renderer reads figures by key (the summary keeps only the ones read)")

    items = values


def quoted(results: dict) -> dict[str, dict[str, set[str]]]:
    """Per benchmark, the figures the documents' renderers read from ``results``, each with the fields read."""
    watched = {name: _Reads({key: _Reads(f) for key, f in b.get("figures", {}).items()})
               for name, b in results["benchmarks"].items()}
    probe = {**results, "benchmarks": {name: {**b, "figures": watched[name]}
                                       for name, b in results["benchmarks"].items()}}
    for name in [*blocks(), *inlines()]:
        render(name, probe)
    return {name: {key: dict.__getitem__(figures, key).read for key in figures.read}
            for name, figures in watched.items()}


def summarise(results: dict) -> dict:
    """The results with only the figures the documents quote, each with the fields they read (and its unit);
    every benchmark keeps its entry (command, status, note), so the registry and the commands
    stay checkable. Renders every block exactly as ``results`` does (checked here)."""
    keys = quoted(results)
    summary = {k: results[k] for k in ("mode", "machine", "seconds", "not_run", "reruns") if k in results}
    summary["benchmarks"] = {
        name: {**{k: b[k] for k in BENCH_FIELDS if k in b},
               "figures": {key: {k: v for k, v in f.items() if k in FIGURE_FIELDS or k in keys[name][key]}
                           for key, f in b.get("figures", {}).items() if key in keys[name]}}
        for name, b in results["benchmarks"].items()}
    differ = [n for n in [*blocks(), *inlines()] if render(n, summary) != render(n, results)]
    assert not differ, f"the summary renders {differ} differently from the full results"
    return summary


def load(path: Path = SUMMARY) -> dict:
    return json.loads(path.read_text())


def save(summary: dict, path: Path = SUMMARY) -> None:
    path.write_text(json.dumps(summary, indent=1, ensure_ascii=False) + "\n")


def write(results: dict) -> None:
    """Rewrite every document's blocks from ``results``."""
    for path in documents():
        text = path.read_text()
        if names_in(text):
            path.write_text(rewrite(text, results))


def update(results: dict) -> dict:
    """After a run: keep the quoted figures of ``results`` (full) in bench/summary.json, rewrite the documents."""
    summary = summarise(results)
    save(summary)
    write(summary)
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true")
    parser.add_argument("--print", action="store_true")
    parser.add_argument("--from", dest="full", type=Path, metavar="RESULTS_JSON",
                        help=f"summarise these full results into bench/summary.json first (run_all writes {FULL})")
    args = parser.parse_args(argv)
    if args.full:
        update(json.loads(args.full.read_text()))
        print(f"bench/summary.json written from {args.full}; documents rewritten")
        return 0
    results = load()
    if args.print:
        print("\n\n".join(render(n, results) for n in placement()))
    elif args.check:
        differ = stale_documents(results)
        print(f"blocks differ from bench/summary.json: {differ}; run bench/readme_table.py" if differ
              else "every generated block matches bench/summary.json")
        return 1 if differ else 0
    else:
        write(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
