"""Add Default Accessories on the default avatar (bpy module): seconds, with and without one BLAS thread.

    .venv/blender45/bin/python bench/accessories_speed.py [--busy N] [--reps 3]

What it includes: the operator as a user runs it (four accessories made, registered, their bases fitted
and their 59 shape keys written); not the avatar's own set-up (done once before). ``--busy N`` runs N
other processes doing multi-threaded BLAS products meanwhile, as other programs (a test run) would. "default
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
sys.path.insert(0, str(ROOT / "bench"))

import figures  # noqa: E402


def _spin(stop) -> None:
    """Another program's BLAS work (OpenBLAS on its own threads), as a second Blender or a test run does."""
    import numpy as np

    a = np.random.default_rng(0).random((400, 400))
    while not stop.is_set():
        a = a @ a
        a /= np.abs(a).max()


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
    parser.add_argument("--busy", type=int, default=0, metavar="N",
                        help="N other processes doing multi-threaded BLAS products meanwhile")
    parser.add_argument("--reps", type=int, default=3)
    args = parser.parse_args(argv)

    from emotional_avatar.cli.blender_layer import register_extension
    from emotional_avatar.deform import basis

    register_extension()
    stop = multiprocessing.Event()
    spinners = [multiprocessing.Process(target=_spin, args=(stop,), daemon=True) for _ in range(args.busy)]
    for spinner in spinners:
        spinner.start()
    one_thread = basis.one_blas_thread
    try:
        for label, limit in (("one BLAS thread", one_thread), ("default threads", contextlib.nullcontext)):
            basis.one_blas_thread = limit
            seconds = time_accessories(args.reps)
            figures.value("one_thread_s" if limit is one_thread else "default_threads_s", statistics.median(seconds),
                          "s", f"Add Default Accessories on the set-up default avatar, the basis solve with {label}, "
                          f"median of {len(seconds)}" + (f", {args.busy} BLAS processes meanwhile" if args.busy else ""))
            print(f"Add Default Accessories, {label}{f', {args.busy} BLAS processes meanwhile' if args.busy else ''}: "
                  f"median {statistics.median(seconds):.2f} s (runs: {', '.join(f'{s:.2f}' for s in seconds)})")
    finally:
        basis.one_blas_thread = one_thread
        stop.set()
        for spinner in spinners:
            spinner.join(5)
    sys.stdout.flush()
    os._exit(0)                          # the bpy module may hang in its static destructors at exit


if __name__ == "__main__":
    sys.exit(main())
