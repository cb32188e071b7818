"""How long `scripts/test.sh` takes (docs/testing.md, and the README's rounded figure): from its last run, which
bench/suite_durations.py reads from build/test_run.json (the script writes it)."""

from __future__ import annotations

from .format import figure, value


def _min(r: dict, key: str) -> str:
    return f"{value(r, 'test_run', key) / 60:.1f} min"


def _how(r: dict) -> str:
    """"a fresh clone, 2 cores, exit status 0": how the run went, without its date and commit."""
    fresh = value(r, "test_run", "fresh_venvs")
    cpus = figure(r, "test_run", "total_s")["what"].split(" cores,")[0].rsplit(", ", 1)[-1]
    return (f"{'a fresh clone, the venvs made by the run' if fresh else 'venvs already made'}, {cpus} cores, exit "
            f"status {value(r, 'test_run', 'exit_status'):.0f}")


def test_durations(r: dict) -> str:
    return (f"on its last recorded run ({_how(r)}) set-up took {_min(r, 'setup_s')}, the suites "
            f"{_min(r, 'blender45_s')} (Blender 4.5) and {_min(r, 'blender53_s')} (5.3), the real-Blender scenario "
            f"{_min(r, 'real_blender_s')}: {_min(r, 'total_s')} in all")


def test_total(r: dict) -> str:
    """The whole run to the nearest five minutes, for the README."""
    minutes = value(r, "test_run", "total_s") / 60
    return f"about {max(5, 5 * round(minutes / 5)):.0f} minutes"


INLINE = {"test_durations": test_durations, "test_total": test_total}
