"""bench/timing_history.py: a pinned figure's spread pools every session of the same code, and only those."""

import copy
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import run_all  # noqa: E402
import timing_history  # noqa: E402


def results_file(date: str, code: str, runs: list[float], note: str = "per-frame") -> dict:
    """A results file as run_all writes it: one pinned benchmark, one timing figure over ``runs``."""
    figure = {"unit": "ms", "what": "one product", "runs": len(runs), "kind": "value",
              **timing_history.spread("median", runs)}
    bench = {"one_core": True, "status": "ok", "note": note, "code": {"hash": code, "files": ["bench/x.py"]},
             "figures": {"frame_ms": figure}}
    return {"mode": "full", "seconds": 60.0,
            "machine": {"date_utc": date, "git_commit": "abc", "loadavg_start": [0.1, 0.1, 0.1],
                        "loadavg_end": [0.2, 0.2, 0.2]},
            "benchmarks": {"deform": bench}}


def history_of(*results) -> dict:
    history = {"sessions": []}
    for r in results:
        for record in timing_history.session_records(r):
            assert timing_history.append(history, record)
    return history


def test_the_spread_covers_every_session_of_the_same_code_and_no_other():
    monday = results_file("2026-12-21 10:00 UTC", "c1", [4.0, 4.2])
    tuesday = results_file("2026-12-22 10:00 UTC", "c1", [6.0, 6.5])
    changed = results_file("2026-12-23 10:00 UTC", "c2", [1.0, 1.1])
    history = history_of(monday, tuesday, changed)
    timing_history.pool(tuesday, history)
    f = tuesday["benchmarks"]["deform"]["figures"]["frame_ms"]
    assert (f["median_runs_low"], f["median_runs_high"], f["runs"], f["sessions"]) == (4.0, 6.5, 4, 2)
    assert f["median_low"] < 4.0 and f["median_high"] > 6.5, "two sessions predict another only loosely"
    assert f["this_session"]["median"] == 6.25, "the session's own figure is kept beside the pooled one"
    assert tuesday["benchmarks"]["deform"]["pooled"]["days"] == 2


def test_pooling_twice_changes_nothing():
    a, b = results_file("2026-12-21 10:00 UTC", "c1", [4.0, 4.2]), results_file("2026-12-22 10:00 UTC", "c1", [6.0])
    history = history_of(a, b)
    timing_history.pool(b, history)
    once = copy.deepcopy(b)
    timing_history.pool(b, history)
    assert b == once


def test_a_session_is_recorded_once_and_a_rerun_is_its_own_session():
    full = results_file("2026-12-21 10:00 UTC", "c1", [4.0, 4.2])
    history = history_of(full)
    again = timing_history.session_records(full)[0]
    assert not timing_history.append(history, again), "the same session twice"
    merged = copy.deepcopy(full)
    merged["benchmarks"]["deform"]["note"] += " [re-run alone on 2026-12-22 09:00 UTC, commit def, load [0.5, 0.4]]"
    (record,) = timing_history.session_records(merged)
    assert (record["date_utc"], record["git_commit"], record["loadavg_start"]) == \
        ("2026-12-22 09:00 UTC", "def", [0.5, 0.4])


def test_the_code_hash_follows_the_files_content():
    files = {"a.py": b"x = 1", "b.py": b"y = 2"}
    before = timing_history.code_hash(list(files), files.get)
    assert timing_history.code_hash(["b.py", "a.py"], files.get) == before, "order does not matter"
    files["b.py"] = b"y = 3"
    assert timing_history.code_hash(list(files), files.get) != before
    assert timing_history.code_hash(["a.py", "gone.py"], files.get) is None, "a missing file: not the same code"


def test_compare_judges_the_second_sessions_own_figure_against_the_pooled_spread(tmp_path, capsys):
    earlier = [results_file(f"2026-12-{day} 10:00 UTC", "c1", runs)
               for day, runs in ((19, [5.0, 5.2]), (20, [4.5, 4.6]))]
    a = results_file("2026-12-21 10:00 UTC", "c1", [4.0, 4.2])
    b = results_file("2026-12-22 10:00 UTC", "c1", [6.0, 6.4])
    timing_history.pool(a, history_of(*earlier, a))      # three sessions: about 2.6-7.8 ms
    timing_history.pool(b, history_of(*earlier, a, b))   # b's pooled median (4.9) would fall inside; its own is 6.2
    (tmp_path / "a.json").write_text(json.dumps(a))
    (tmp_path / "b.json").write_text(json.dumps(b))
    assert run_all.compare(tmp_path / "a.json", tmp_path / "b.json") == 0
    assert "B 6.20 ms" in capsys.readouterr().out
    b["benchmarks"]["deform"]["figures"]["frame_ms"]["this_session"]["median"] = 9.0
    (tmp_path / "b.json").write_text(json.dumps(b))
    assert run_all.compare(tmp_path / "a.json", tmp_path / "b.json") == 1


def test_the_stated_spread_holds_another_session_as_often_as_it_says():
    """Sessions whose speed moves from day to day (log-normal, 20%) around runs that agree within one: the
    interval from three sessions holds a fourth's median 95% of the time; their runs' range about half."""
    rng = np.random.default_rng(0)
    inside = within_runs = 0
    trials = 2000
    for _ in range(trials):
        day = np.exp(rng.normal(0.0, 0.2, 4))
        sessions = [list(d * np.exp(rng.normal(0.0, 0.03, 2))) for d in day]
        stated = timing_history.pooled_spread("median", sessions[:3])
        later = float(np.median(sessions[3]))
        inside += stated["median_low"] <= later <= stated["median_high"]
        within_runs += stated["median_runs_low"] <= later <= stated["median_runs_high"]
    assert 0.93 < inside / trials < 0.98
    assert within_runs / trials < 0.7
