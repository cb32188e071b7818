"""Add Default Accessories on the default avatar (bpy module): seconds, with and without one BLAS thread.

    .venv/blender45/bin/python bench/accessories_speed.py [--busy] [--reps 3]

What it includes: the operator as a user runs it (four accessories made, registered, their bases fitted
and their 59 shape keys written); not the avatar's own set-up (done once before). ``--busy`` keeps the
second core busy with a spinning process, as another program (or the live worker) would. "default
threads" runs the deformation-basis solve with OpenBLAS's own thread count instead of one
(``emotional_avatar.deform.basis.one_blas_thread``).
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _spin(stop) -> None:
    while not stop.is_set():
        pass


def time_accessories(reps: int) -> list[float]:
    import bpy

    seconds = []
    for _ in range(reps):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.ops.avatar.add_default_avatar('EXEC_DEFAULT')
        bpy.ops.avatar.setup_avatar('EXEC_DEFAULT')
        t0 = time.perf_counter()
        bpy.ops.avatar.add_default_accessories('EXEC_DEFAULT')
        seconds.append(time.perf_counter() - t0)
    return seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", action="store_true", help="keep the second core busy")
    parser.add_argument("--reps", type=int, default=3)
    args = parser.parse_args(argv)

    from emotional_avatar.cli.blender_layer import register_extension
    from emotional_avatar.deform import basis

    register_extension()
    stop = multiprocessing.Event()
    spinner = multiprocessing.Process(target=_spin, args=(stop,), daemon=True) if args.busy else None
    if spinner is not None:
        spinner.start()
    one_thread = basis.one_blas_thread
    try:
        for label, limit in (("one BLAS thread", one_thread), ("default threads", contextlib.nullcontext)):
            basis.one_blas_thread = limit
            seconds = time_accessories(args.reps)
            print(f"Add Default Accessories, {label}{', second core busy' if args.busy else ''}: "
                  f"median {statistics.median(seconds):.2f} s (runs: {', '.join(f'{s:.2f}' for s in seconds)})")
    finally:
        basis.one_blas_thread = one_thread
        stop.set()
        if spinner is not None:
            spinner.join(5)
    sys.stdout.flush()
    os._exit(0)                          # the bpy module may hang in its static destructors at exit


if __name__ == "__main__":
    sys.exit(main())
