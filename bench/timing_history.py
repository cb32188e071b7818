"""Every session's pinned timings on this machine, so a figure's spread covers more than one sitting.

    .venv/blender45/bin/python bench/timing_history.py                    # the sessions on record, per benchmark
    .venv/blender45/bin/python bench/timing_history.py --add RESULTS.json # record a results file made earlier
    .venv/blender45/bin/python bench/timing_history.py --pool build/bench/results.json   # restate it over the history

Two runs back to back agree closely; two sessions on different days of this shared machine do not (its
single-core read bandwidth measured 6.4 GB/s one day and 18.8 GB/s another). A spread taken from the runs
of one session therefore promised more than a second session kept. So ``bench/run_all.py``
appends each session's pinned figures to ``bench/timing_history.json`` and states, for each of them, the
median of every run and a 95% prediction interval for another session's median (:func:`pooled_spread`) over
every session on record *of the same code*: each benchmark's child
hashes the project files it imported (``bench/pinned.py``), and a session whose hash differs (the code it
timed changed) is kept in the file but not pooled.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
HISTORY = ROOT / "bench" / "timing_history.json"


# -- the code a benchmark timed -----------------------------------------------------------------------------
def code_hash(files: list[str], read) -> str | None:
    """sha1 over the project files a benchmark imported, each read by ``read(path) -> bytes | None``
    (None: the file is not there, e.g. at an older commit, so the code differs)."""
    digest = hashlib.sha1()
    for path in sorted(files):
        content = read(path)
        if content is None:
            return None
        digest.update(path.encode() + b"\0" + content + b"\0")
    return digest.hexdigest()[:12]


def read_worktree(path: str) -> bytes | None:
    file = ROOT / path
    return file.read_bytes() if file.exists() else None


def read_at(commit: str):
    """A reader of files as they were at ``commit``."""
    def read(path: str) -> bytes | None:
        out = subprocess.run(["git", "show", f"{commit}:{path}"], cwd=ROOT, capture_output=True)
        return out.stdout if out.returncode == 0 else None
    return read


# -- the file ------------------------------------------------------------------------------------------
def load(path: Path = HISTORY) -> dict:
    if not path.exists():
        return {"sessions": []}
    history = json.loads(path.read_text())
    if not isinstance(history.get("sessions"), list):
        raise ValueError(f"{path}: not a timing history (no 'sessions' list)")
    return history


def save(history: dict, path: Path = HISTORY) -> None:
    path.write_text(json.dumps(history, indent=1) + "\n")


RERUN = re.compile(r"\[re-run alone on ([^,]+), commit ([^,]+), load (\[[^\]]*\])\]")


def session_records(results: dict, code_of=None) -> list[dict]:
    """The sessions in one results file: the main run's, and one per re-run (``run_all --only`` merges a
    re-run into the file and stamps its benchmarks' notes). Per pinned benchmark that ran cleanly: its code
    hash and each figure's run medians. ``code_of(name, bench, commit) -> (hash, files)`` supplies the hash
    for files written before run_all recorded one."""
    m = results["machine"]
    sessions = {}
    for name, bench in results["benchmarks"].items():
        if not bench.get("one_core") or bench.get("status") != "ok" or results.get("mode") != "full":
            continue
        stamp = RERUN.search(bench.get("note", ""))
        date, commit, load = ((stamp[1], stamp[2], json.loads(stamp[3])) if stamp
                              else (m["date_utc"], m["git_commit"], m["loadavg_start"]))
        record = sessions.setdefault(date, {"date_utc": date, "git_commit": commit, "loadavg_start": load,
                                            "benchmarks": {}})
        code, files = (code_of(name, bench, commit.split()[0]) if code_of
                       else ((bench.get("code") or {}).get("hash"), (bench.get("code") or {}).get("files")))
        record["benchmarks"][name] = {
            "code": code, "files": files,
            "figures": {key: {"unit": f["unit"], "median_runs": own(f)["median_runs"],
                              **({"p95_runs": own(f)["p95_runs"]} if "p95_runs" in own(f) else {})}
                        for key, f in bench["figures"].items()}}
    return list(sessions.values())


def own(figure: dict) -> dict:
    """A figure as its own session measured it (results files written after pooling keep it apart)."""
    return figure.get("this_session", figure)


def append(history: dict, record: dict) -> bool:
    """Add a session unless the same one (date and figures) is there already; True if added."""
    if any(old["date_utc"] == record["date_utc"] and old["benchmarks"] == record["benchmarks"]
           for old in history["sessions"]):
        return False
    if record["benchmarks"]:
        history["sessions"].append(record)
        history["sessions"].sort(key=lambda s: s["date_utc"])
    return bool(record["benchmarks"])


# -- pooling ---------------------------------------------------------------------------------------------
def pooled_sessions(history: dict, name: str, code: str | None, until: str | None = None) -> list[dict]:
    """The sessions on record of benchmark ``name`` that timed the same code (up to the date ``until``)."""
    return [s for s in history["sessions"] if code is not None and s["benchmarks"].get(name, {}).get("code") == code
            and (until is None or s["date_utc"] <= until)]


def session_date(results: dict, bench: dict) -> str:
    """When a results file's benchmark ran: its re-run stamp's date, else the file's."""
    stamp = RERUN.search(bench.get("note", ""))
    return stamp[1] if stamp else results["machine"]["date_utc"]


def pool(results: dict, history: dict) -> None:
    """Restate each pinned figure over every session of the same code up to its own (a later one is what a
    second run checks it against): the median of all their runs and a prediction interval
    (:func:`pooled_spread`); this session's own figures move to ``this_session``."""
    for name, bench in results["benchmarks"].items():
        code = (bench.get("code") or {}).get("hash")
        sessions = pooled_sessions(history, name, code, until=session_date(results, bench))
        if not bench.get("one_core") or not sessions:
            continue
        bench["pooled"] = {"sessions": len(sessions), "days": len({s["date_utc"][:10] for s in sessions}),
                           "first": sessions[0]["date_utc"], "last": sessions[-1]["date_utc"], "code": code}
        for key, figure in bench["figures"].items():
            series = [s["benchmarks"][name]["figures"].get(key) for s in sessions]
            series = [x for x in series if x]
            if not series:
                continue
            figure["this_session"] = figure.get("this_session") or {
                k: figure[k] for k in list(figure) if k.startswith(("median", "p95"))}   # pooling twice: same
            figure.update(pooled_spread("median", [x["median_runs"] for x in series]))
            if "p95" in figure and all("p95_runs" in x for x in series):
                figure.update(pooled_spread("p95", [x["p95_runs"] for x in series]))
            figure["runs"] = sum(len(x["median_runs"]) for x in series)
            figure["sessions"] = len(series)


def spread(name: str, values: list[float]) -> dict:
    return {name: statistics.median(values), f"{name}_low": min(values), f"{name}_high": max(values),
            f"{name}_runs": values}


#: the stated spread of a figure pooled over sessions covers another session's median this often
COVERAGE = 0.95


def pooled_spread(name: str, sessions: list[list[float]]) -> dict:
    """The median of every run, and as its spread a prediction interval for another session's median.

    The lowest and highest of a few sessions' runs is no such interval: the next of n samples falls outside
    their range with probability 2 / (n + 1), and between sessions the machine's speed moves more than
    within one. So, from each session's median (the figures are ratios of speeds: on their logarithms, where
    all are positive), the t interval ``mean +- t(n-1) s sqrt(1 + 1/n)`` at :data:`COVERAGE`, never narrower
    than the runs seen. With one session, the runs' range (and "sessions" says 1).
    """
    from scipy.stats import t as student_t

    runs = [v for session in sessions for v in session]
    out = spread(name, runs)
    out[f"{name}_runs_low"], out[f"{name}_runs_high"] = out[f"{name}_low"], out[f"{name}_high"]
    medians = np.array([statistics.median(session) for session in sessions], dtype=np.float64)
    if len(medians) < 2:
        return out
    log = bool((medians > 0).all())
    x = np.log(medians) if log else medians
    half = student_t.ppf(0.5 + COVERAGE / 2, len(x) - 1) * x.std(ddof=1) * np.sqrt(1 + 1 / len(x))
    low, high = (np.exp([x.mean() - half, x.mean() + half]) if log else (x.mean() - half, x.mean() + half))
    out[f"{name}_low"], out[f"{name}_high"] = min(float(low), min(runs)), max(float(high), max(runs))
    out[f"{name}_interval"] = f"{COVERAGE:.0%} prediction, {len(x)} sessions"
    return out


# -- command line ----------------------------------------------------------------------------------------
def add_results_file(history: dict, path: Path, files_from: dict) -> int:
    """Record a results file written before run_all hashed code; return how many sessions were new. The hash
    is taken of the files the newest session on record imported for that benchmark, as they were at the
    session's commit (uncommitted changes, where it says it had some, are not known and not counted)."""
    def code_of(name, bench, commit):
        if (bench.get("code") or {}).get("hash"):           # recorded by the run itself
            return bench["code"]["hash"], bench["code"]["files"]
        files = files_from.get(name)
        return (code_hash(files, read_at(commit)) if files else None), files

    return sum(append(history, r) for r in session_records(json.loads(path.read_text()), code_of))


def latest_files(history: dict) -> dict:
    """Per benchmark, the project files its newest session on record imported."""
    out = {}
    for s in history["sessions"]:
        for name, b in s["benchmarks"].items():
            if b.get("files"):
                out[name] = b["files"]
    return out


def summary(history: dict) -> str:
    lines = []
    for s in history["sessions"]:
        codes = ", ".join(f"{n} {b['code'] or '?'}" for n, b in s["benchmarks"].items())
        lines.append(f"{s['date_utc']}  commit {s['git_commit']:<38} load {s['loadavg_start'][0]:>4}  {codes}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--add", nargs="+", type=Path, metavar="RESULTS_JSON",
                        help="record these results files (written by run_all before it kept a history)")
    parser.add_argument("--pool", nargs="+", type=Path, metavar="RESULTS_JSON",
                        help="restate these results files' pinned figures over the sessions on record")
    args = parser.parse_args(argv)
    history = load()
    if args.add:
        files = latest_files(history)
        for path in args.add:
            print(f"{path}: {add_results_file(history, path, files)} session(s) added")
        save(history)
    for path in args.pool or []:
        results = json.loads(path.read_text())
        pool(results, history)
        path.write_text(json.dumps(results, indent=1) + "\n")
        print(f"{path}: pooled")
    print(summary(history))
    return 0


if __name__ == "__main__":
    sys.exit(main())
