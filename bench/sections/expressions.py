"""docs/expressions.md and docs/foreign_heads.md: the legibility, bake-transfer and foreign-heads tables.

From three benchmarks (``bench/run_all.py --only expression_legibility bake_transfer foreign_heads``):
``expression_legibility.py`` (the EA keys rendered and read back by the project's network),
``bake_transfer.py`` (the default bake: does the avatar show the person's class) and ``foreign_heads.py``
(Avatar Set-up and the keys on heads made by code). Parameters (512 px, ±15°, the bound 4.0) stay in the
documents' prose; every measured number comes from here.
"""

from __future__ import annotations

import re

from .format import Missing, figure, has, missing_line, num, runs, value

LEGIBILITY, BAKE, HEADS = "expression_legibility", "bake_transfer", "foreign_heads"
KEYS = ("neutral", "happy", "angry", "surprised", "sad")
ENGINES = {"workbench": "Workbench", "cycles": "Cycles"}
NOUNS = {"happy": "happiness", "angry": "anger", "surprised": "surprise", "sad": "sadness"}
FULL, HALF = 1.0, 0.5
VIDEOS = {"smile_neutral": "smile_neutral ({frames} frames)", "sad_to_happy": "sad_to_happy (crying, then laughing)"}
HEAD_ROWS = {"default": "default", "remeshed": "remeshed (voxel, closed mouth)",
             "dense": "dense (decimated, subdivided)", "reshaped": "reshaped (proportions; metres, Z up)",
             "slit": "slit mouth, loose eyes and teeth", "centimetres": "centimetres, Y up", "mask": "face-only mask"}
#: the EA keys, as foreign_heads names them in its figures
HEAD_KEYS = ("happy", "angry", "surprised", "sad", "brow_narrow", "mouth_open")
NECK_MM = 0.5                                           # the bound on the neck cut's motion (a parameter)
DEFAULT_KS = 0.1                                        # the rig's stretching weight unless a key folds


# -- expression_legibility ----------------------------------------------------------------------------------
def _weight(name: str, weight: float) -> float:
    return 0.0 if name == "neutral" else weight            # neutral is every key at 0


def _engines(results: dict) -> list[str]:
    found = [e for e in ENGINES if has(results, LEGIBILITY, f"{e}_neutral_0.0_renders")]
    if not found:
        raise Missing(f"{LEGIBILITY}.workbench_neutral_0.0_renders")
    return found


def _reads(results: dict, name: str, weight: float) -> tuple[int, int]:
    """(renders read as the key, renders) over the engines and yaws."""
    w = _weight(name, weight)
    hits = sum(value(results, LEGIBILITY, f"{e}_{name}_{w:.1f}_hits") for e in _engines(results))
    renders = sum(value(results, LEGIBILITY, f"{e}_{name}_{w:.1f}_renders") for e in _engines(results))
    return int(hits), int(renders)


def _classes(results: dict, key: str) -> list[str]:
    """The network's classes as the per-render figure names them in its ``what``."""
    what = figure(results, LEGIBILITY, key)["what"]
    return [c.strip() for c in re.search(r"\(classes: ([^;]+);", what).group(1).split(",")]


def _yaw(text: str) -> str:
    y = int(text)
    return "0°" if y == 0 else f"{'+' if y > 0 else '−'}{abs(y)}°"


def misses(results: dict, weight: float = FULL) -> list[str]:
    """Each render at ``weight`` (neutral: at 0) the network read as another class: "angry, Cycles, +15°, read
    neutral"."""
    figures = results["benchmarks"].get(LEGIBILITY, {}).get("figures", {})
    out = []
    for engine in _engines(results):
        for name in KEYS:
            w = _weight(name, weight)
            pattern = re.compile(rf"^{engine}_{name}_{w:.1f}_([+-]\d+)_read$")
            for key in sorted((k for k in figures if pattern.match(k)), key=lambda k: int(pattern.match(k).group(1))):
                classes = _classes(results, key)
                read = int(figures[key]["median"])
                if read != classes.index(name):
                    seen = "no face found" if read < 0 else f"read {classes[read]}"
                    out.append(f"{name}, {ENGINES[engine]}, {_yaw(pattern.match(key).group(1))}, {seen}")
    return out


def legibility_table(results: dict) -> list[str]:
    full = [_reads(results, k, FULL) for k in KEYS]
    sizes = {n for _, n in full}
    each = f" ({sizes.pop()} renders each)" if len(sizes) == 1 else ""
    p_net = [num(value(results, LEGIBILITY, f"p_net_{k}_{_weight(k, FULL):.1f}"), 2) for k in KEYS]
    half = ["—"] + ["{}/{}".format(*_reads(results, k, HALF)) for k in KEYS[1:]]
    return [
        "| `bench/expression_legibility.py` (512 px, yaw −15°/0°/+15°, Workbench + Cycles) | neutral | happy | "
        "angry | surprised | sad |",
        "|---|---|---|---|---|---|",
        f"| read as the key, each EA key at 1.0{each} | " + " | ".join(f"{h}/{n}" for h, n in full) + " |",
        "| mean P(key) | " + " | ".join(p_net) + " |",
        "| at 0.5 | " + " | ".join(half) + " |"]


def full_weight(results: dict) -> str:
    """ "29 of 30 renders at full weight read as their key (the miss: ...)"."""
    hits = value(results, LEGIBILITY, "net_full_hits")
    renders = value(results, LEGIBILITY, "net_full_renders")
    missed = misses(results)
    text = f"{hits:.0f} of {renders:.0f} renders at full weight read as their key"
    if not missed:
        return text + " (no miss)"
    return text + f" (the miss{'es' if len(missed) > 1 else ''}: {'; '.join(missed)})"


def half_weight(results: dict) -> str:
    """ "At half weight only surprise reads": the keys read in most of their renders at 0.5."""
    reading = [NOUNS[k] for k in KEYS[1:] if 2 * _reads(results, k, HALF)[0] > _reads(results, k, HALF)[1]]
    if not reading:
        return "At half weight no key reads"
    if len(reading) == len(KEYS) - 1:
        return "At half weight every key reads"
    names = reading[0] if len(reading) == 1 else ", ".join(reading[:-1]) + " and " + reading[-1]
    return f"At half weight only {names} read{'s' if len(reading) == 1 else ''}"


# -- bake_transfer --------------------------------------------------------------------------------------------
def bake_table(results: dict) -> list[str]:
    rows = []
    for video, label in VIDEOS.items():
        agree, judged, base = (value(results, BAKE, f"{video}_{k}") for k in ("agree", "judged", "majority"))
        frames = value(results, BAKE, f"{video}_video_frames")
        rows.append(f"| {label.format(frames=f'{frames:.0f}')} | {agree:.0f}/{judged:.0f} = {num(agree / judged, 2)} "
                    f"| {base:.0f}/{judged:.0f} |")
    return ["| `bench/bake_transfer.py` (the default bake, head turn off; 24 frames a video; the person's frame and "
            "the frontal avatar's render, each judged by the network) | agree | always the person's commonest class |",
            "|---|---|---|", *rows]


# -- foreign_heads --------------------------------------------------------------------------------------------
def _inverted(results: dict, head: str) -> str:
    """ "0", or the keys that fold; and the shell's stiffness where set-up stiffened it (fold_free.py)."""
    worst = value(results, HEADS, f"{head}_inverted")
    per_key = [(value(results, HEADS, f"{head}_{k}_inverted"), k) for k in HEAD_KEYS]
    text = "0" if not worst else ", ".join(f"{n:.0f} ({k.replace('_', ' ')})"
                                           for n, k in sorted(per_key, key=lambda x: -x[0]) if n)
    ks = value(results, HEADS, f"{head}_ks")
    return text if ks == DEFAULT_KS else f"{text} (shell stiffened: ks {ks:g})"


def setup_time(results: dict, head: str) -> str:
    """Avatar Set-up's time on ``head``: the pinned, repeated figure of the setup benchmark where it has the head,
    else foreign_heads' own unpinned single run (marked so)."""
    key = "default_seconds" if head == "default" else f"foreign_{head}_seconds"
    if has(results, "setup", key):
        return f"{runs(figure(results, 'setup', key))} s"
    return f"{value(results, HEADS, f'{head}_setup_s'):.1f} s (unpinned)"


def head_row(results: dict, head: str) -> str:
    f = lambda k: value(results, HEADS, f"{head}_{k}")      # noqa: E731
    masked = f("back_vertices") == 0                      # a mask: its neck cut is the rim, it has no back
    neck = f("neck_cut_mm")
    neck_text = (f"rim: {num(neck)} mm" + (" (carries the jaw's handles)" if neck > NECK_MM else "")) if masked \
        else f"{neck:.2f} mm"
    cross = f("lips_cross")
    cross_text = "no" if not cross else f"yes ({cross:.0f} keys)"
    back_text = "—" if masked else f"{f('back_mm'):.2f} mm"
    return (f"| {HEAD_ROWS[head]} | {f('vertices'):,.0f} | {setup_time(results, head)} | {100 * f('fixed'):.0f}% "
            f"| {_inverted(results, head)} | {num(f('mouth_stretch'))} | {cross_text} | {neck_text} | {back_text} |")


def heads_table(results: dict) -> list[str]:
    return ["| `bench/foreign_heads.py` (every EA key at 1.0; worst over the keys) | vertices | set-up | fixed | "
            "inverted triangles | mouth stretch | lips cross | neck cut | back of head |",
            "|---|---|---|---|---|---|---|---|---|", *(head_row(results, h) for h in HEAD_ROWS)]


def remeshed_mouth(results: dict) -> str:
    """What the closed-mouth head does once Avatar Set-up has cut it: folds around the mouth and elsewhere."""
    f = lambda k: value(results, HEADS, f"remeshed_{k}")      # noqa: E731
    mouth = max(f(f"{k}_inverted_mouth") for k in HEAD_KEYS)
    elsewhere = [(f(f"{k}_inverted") - f(f"{k}_inverted_mouth"), k) for k in HEAD_KEYS]
    elsewhere = [f"{n:.0f} in {k.replace('_', ' ')}" for n, k in elsewhere if n]
    text = (f"no key folds a triangle around the mouth ({mouth:.0f}), the mouth stretches at most "
            f"{num(f('mouth_stretch'))}" if not mouth else
            f"the keys fold up to {mouth:.0f} triangles around the mouth, stretch up to {num(f('mouth_stretch'))}")
    return text + (f"; elsewhere on the face: {', '.join(elsewhere)}" if elsewhere else "")


def _guard(bench: str, make):
    def render(results: dict) -> list[str]:
        try:
            return make(results)
        except Missing as exc:
            return missing_line(bench, exc)
    return render


def _inline(bench: str, make):
    def render(results: dict) -> str:
        try:
            return make(results)
        except Missing as exc:
            return f"(not in this run: {exc.args[0]} missing; `bench/run_all.py --only {bench}`)"
    return render


BLOCKS = {"expressions_legibility": _guard(LEGIBILITY, legibility_table),
          "expressions_bake": _guard(BAKE, bake_table),
          "expressions_heads": _guard(HEADS, heads_table)}

INLINE = {
    "expressions_full_weight": _inline(LEGIBILITY, full_weight),
    "expressions_half_weight": _inline(LEGIBILITY, half_weight),
    "expressions_jaw_stretch": _inline(HEADS, lambda r: num(value(r, HEADS, "artists_jawOpen_mouth_stretch"))),
    "expressions_remeshed_mouth": _inline(HEADS, remeshed_mouth),
    "expressions_mask_ks": _inline(HEADS, lambda r: f"{value(r, HEADS, 'mask_ks'):g}"),
}
