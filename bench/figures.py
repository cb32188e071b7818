"""Figures a benchmark hands to ``bench/run_all.py``: one JSON line each, appended to ``$EA_BENCH_FIGURES``.

A benchmark still prints its figures for a reader; it also calls :func:`samples` (per-frame timings and
the like: run_all keeps their median and p95) or :func:`value` (one number per run: an accuracy, a
set-up time). Without the variable (a script run by hand) both do nothing. Each figure names what it
includes (``what``), which run_all copies into bench/RESULTS.md beside the number.
"""

from __future__ import annotations

import json
import os

ENV = "EA_BENCH_FIGURES"


def _write(row: dict) -> None:
    path = os.environ.get(ENV)
    if not path:
        return
    with open(path, "a", encoding="utf-8") as out:     # appended and closed at once: os._exit may follow
        out.write(json.dumps(row) + "\n")


def samples(key: str, values, unit: str, what: str) -> None:
    """Many measurements of one thing in this run (e.g. per-frame milliseconds): median and p95 are kept."""
    _write({"key": key, "unit": unit, "what": what, "samples": [float(v) for v in values]})


def value(key: str, number: float, unit: str, what: str) -> None:
    """One number per run (an accuracy, the seconds of one set-up)."""
    _write({"key": key, "unit": unit, "what": what, "value": float(number)})


def meta(**info) -> None:
    """Facts about the run itself (CPU affinity, BLAS threads): recorded once by bench/pinned.py."""
    _write({"meta": info})
