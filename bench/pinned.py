"""Run one benchmark script as run_all.py asks: pinned to one CPU, BLAS and OpenMP on one thread.

    python bench/pinned.py SCRIPT [ARGS...]        # normally started by bench/run_all.py

The thread-count variables (OMP/OPENBLAS/MKL/NUMEXPR_NUM_THREADS) are set by run_all in this process's
environment, so they hold before numpy loads. Here, before the script runs: ``os.sched_setaffinity`` to
``$EA_BENCH_CPU`` (when set), numpy and scipy imported and ``threadpoolctl`` limited to one thread (when
``$EA_BENCH_ONE_THREAD`` is 1); what was obtained (the affinity, each thread pool's size) is recorded as
the run's meta data, so RESULTS.md shows the pinning that held, not the one asked for. When the script
ends, the project files it imported are hashed into the meta data too (``bench/timing_history.py`` pools
only sessions that timed the same code).
"""

from __future__ import annotations

import os
import runpy
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def pin() -> dict:
    """Apply the affinity and thread limits; return what holds afterwards."""
    cpu = os.environ.get("EA_BENCH_CPU")
    if cpu is not None:
        os.sched_setaffinity(0, {int(cpu)})
    info = {"affinity": sorted(os.sched_getaffinity(0))}
    import numpy  # noqa: F401  (load the BLAS numpy and scipy carry, so threadpoolctl sees them)
    import scipy.linalg  # noqa: F401

    try:
        from threadpoolctl import threadpool_info, threadpool_limits
    except ImportError:
        info["thread_pools"] = "threadpoolctl missing"
        return info
    if os.environ.get("EA_BENCH_ONE_THREAD") == "1":
        pin.limiter = threadpool_limits(limits=1)        # kept for the process's life
    info["thread_pools"] = [f"{p['internal_api']} {p.get('version')}: {p['num_threads']} thread(s)"
                            for p in threadpool_info()]
    return info


HARNESS = {"bench/pinned.py", "bench/figures.py", "bench/timing_history.py"}   # around every benchmark, not timed


def imported_project_files(script: Path) -> list[str]:
    """The script and every module it imported from the project (not from .venv), relative to the root."""
    root = HERE.parent
    files = {script}
    for module in list(sys.modules.values()):
        path = getattr(module, "__file__", None)
        if path and path.endswith(".py"):
            files.add(Path(path).resolve())
    rel = (str(f.relative_to(root)) for f in files if f.is_relative_to(root) and not f.is_relative_to(root / ".venv"))
    return sorted(f for f in rel if f not in HARNESS)


def record_code(script: Path) -> None:
    import figures
    import timing_history

    files = imported_project_files(script)
    figures.meta(code={"hash": timing_history.code_hash(files, timing_history.read_worktree), "files": files})


def main() -> None:
    script = Path(sys.argv[1]).resolve()
    sys.path.insert(0, str(HERE))
    import figures

    figures.meta(**pin())
    sys.argv = [str(script), *sys.argv[2:]]
    sys.path.insert(0, str(script.parent))
    code = 0
    real_exit = os._exit

    def exit_after_recording(status):       # scripts that end with os._exit (bpy) skip the code below
        record_code(script)
        real_exit(status)

    os._exit = exit_after_recording
    try:
        runpy.run_path(str(script), run_name="__main__")
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 1)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)          # the bpy 4.5 module can hang in its static destructors at exit (README, developers)


if __name__ == "__main__":
    main()
