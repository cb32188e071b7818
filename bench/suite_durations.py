"""Durations of the last `scripts/test.sh` run (what CI runs): set-up, each suite, the real-Blender scenario.

    python bench/suite_durations.py                       # reads build/test_run.json, written by scripts/test.sh
    python bench/suite_durations.py --file /tmp/ci/main/build/test_run.json

Not a timed benchmark: it reports the wall-clock stages of one real run of the test command (on a fresh clone
when ``fresh_venvs`` is true, i.e. the venvs and wheels were made by that run), so the documents' "how long it takes"
comes from a run and says which. The real-Blender stage includes building or reusing its Debian root.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

STAGES = (("setup_s", "set-up: both venvs, the wheel resolution check, the extension build, the test oracle"),
          ("blender45_s", "pytest tests on the bpy 4.5 module"),
          ("blender53_s", "pytest tests on the bpy 5.3 module"),
          ("real_blender_s", "the real-Blender scenario (the built zip in Debian's Blender 4.3 under Xvfb)"),
          ("total_s", "the whole `bash scripts/test.sh`"))


def main(argv=None) -> int:
    import figures

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--file", type=Path, default=ROOT / "build" / "test_run.json")
    args = parser.parse_args(argv)
    if not args.file.exists():
        sys.exit(f"{args.file} not found: run `bash scripts/test.sh` (it writes the file) or give --file")
    run = json.loads(args.file.read_text())
    origin = (f"`scripts/test.sh` run of {run['date_utc']} at commit {run['commit']}, "
              f"{'a fresh clone (venvs made by the run)' if run['fresh_venvs'] else 'venvs already made'}, "
              f"{run['cpus']} cores, exit status {run['exit_status']}")
    print(f"last test run: {origin}")
    for key, what in STAGES:
        if run.get(key) is None:
            print(f"  {what}: not run")
            continue
        print(f"  {what}: {run[key] / 60:.1f} min")
        figures.value(key, run[key], "s", f"{what}; {origin}")
    figures.value("fresh_venvs", float(bool(run["fresh_venvs"])), "", f"1 if the venvs were made by the run; {origin}")
    figures.value("exit_status", run["exit_status"], "", origin)
    return 0


if __name__ == "__main__":
    sys.exit(main())
