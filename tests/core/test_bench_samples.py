"""bench/live_latency.py keeps its own timings out of the memory growth it checks."""

import importlib.util
import tracemalloc

import pytest

from testdata import ROOT


def _bench():
    spec = importlib.util.spec_from_file_location("live_latency", ROOT / "bench" / "live_latency.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)                # main() alone imports bpy
    return module


def test_recording_timings_allocates_nothing():
    bench = _bench()
    samples = bench.Samples(36_000)                  # 600 s of 60 Hz ticks
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        for i in range(36_000):
            samples.append(i * 1e-6)
        grown = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    assert grown < 4096                             # a list of floats: ~1.4 MB
    assert len(samples) == 36_000
    assert bench.pct(samples, 0.5) == pytest.approx(18.0)
    samples.append(1.0)                              # past capacity: dropped, not grown
    assert len(samples) == 36_000


def test_percentile_of_no_samples_is_nan():
    bench = _bench()
    assert bench.pct(bench.Samples(10), 0.5) != bench.pct(bench.Samples(10), 0.5)
