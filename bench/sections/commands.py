"""Figures in "Two commands on a fresh machine": how long `scripts/test.sh` took on its last run
(bench/test_run.py reads build/test_run.json, which the script writes)."""

from __future__ import annotations

from .format import figure, value


def _min(r: dict, key: str) -> str:
    return f"{value(r, 'test_run', key) / 60:.1f} min"


def test_durations(r: dict) -> str:
    what = figure(r, "test_run", "total_s")["what"]
    origin = what.split("; ", 1)[1]
    return (f"on its last run here ({origin}) set-up took {_min(r, 'setup_s')}, the suites "
            f"{_min(r, 'blender45_s')} (Blender 4.5) and {_min(r, 'blender53_s')} (5.3), the real-Blender scenario "
            f"{_min(r, 'real_blender_s')}, {_min(r, 'total_s')} in all")


INLINE = {"test_durations": test_durations}
