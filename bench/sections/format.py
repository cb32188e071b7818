"""Looking figures up in the results (bench/summary.json) and writing them the same way in every generated block."""

from __future__ import annotations


class Missing(KeyError):
    """A figure a block needs is not in the results (its benchmark not run, or it failed)."""


def figure(results: dict, bench: str, key: str) -> dict:
    """The aggregated figure ``bench.key``: median, median_low/high, p95..., unit, what, runs."""
    try:
        return results["benchmarks"][bench]["figures"][key]
    except KeyError as exc:
        raise Missing(f"{bench}.{key}") from exc


def value(results: dict, bench: str, key: str) -> float:
    """The median of ``bench.key`` (the value itself for a benchmark run once)."""
    return figure(results, bench, key)["median"]


def has(results: dict, bench: str, key: str) -> bool:
    return key in results.get("benchmarks", {}).get(bench, {}).get("figures", {})


def num(x: float, digits: int | None = None) -> str:
    """Three significant digits (or ``digits`` decimals)."""
    if digits is not None:
        return f"{x:.{digits}f}"
    for limit, d in ((10, 2), (100, 1)):
        if abs(x) < limit:
            return f"{x:.{d}f}"
    return f"{x:.0f}"


def runs(f: dict, name: str = "median", digits: int | None = None) -> str:
    """``x`` or ``x (runs a-b)`` for a figure measured in several runs; ``x (a-b)`` where the range is the
    prediction interval of a figure pooled over sessions (bench/timing_history.py)."""
    text = num(f[name], digits)
    if f["runs"] > 1 and num(f[name + "_low"], digits) != num(f[name + "_high"], digits):
        label = "" if f.get(name + "_interval") else "runs "
        text += f" ({label}{num(f[name + '_low'], digits)}-{num(f[name + '_high'], digits)})"
    return text


def timing(f: dict) -> str:
    """Median and p95 of a per-sample figure, each with its run-to-run spread."""
    return f"{runs(f)} {f['unit']} median, p95 {runs(f, 'p95')}"


def fps(f: dict) -> str:
    return f"≈ {1000 / f['median']:.0f} fps"


def command(results: dict, bench: str) -> str:
    """The run_all command of ``bench`` as the results state it (the formula, if the bench is absent)."""
    return f"`{results['benchmarks'].get(bench, {}).get('command', f'bench/run_all.py --only {bench}')}`"


def missing_line(bench: str, exc: Missing) -> list[str]:
    return [f"(Not in this run: {exc.args[0]} missing; `bench/run_all.py --only {bench}` measures it.)"]
