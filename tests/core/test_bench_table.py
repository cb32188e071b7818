"""The README's generated blocks are exactly what bench/readme_table.py makes from bench/results.json."""

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import readme_table  # noqa: E402
import run_all  # noqa: E402


def test_every_readme_block_equals_the_generated_one():
    results = readme_table.load()
    readme = readme_table.README.read_text()
    names = readme_table.names_in(readme)
    assert sorted(names) == sorted(readme_table.blocks() | readme_table.inlines()), \
        "each renderer's block or inline figure appears in README.md, once"
    for name in readme_table.blocks():
        assert readme.count(readme_table.begin_marker(name)) == 1 and readme.count(readme_table.end_marker(name)) == 1
    for name in readme_table.inlines():
        assert readme.count(readme_table.inline_begin(name)) == 1 and readme.count(readme_table.inline_end(name)) == 1
    assert not readme_table.stale(readme, results), "README.md's blocks are stale: run python bench/readme_table.py"


def test_a_block_whose_figure_is_missing_says_so_instead_of_keeping_a_number():
    results = readme_table.load()
    results["benchmarks"]["speed"]["figures"].pop("calibrated_ms")
    text = readme_table.render("performance", results)
    assert "not in this run (speed.calibrated_ms missing)" in text


def test_each_row_names_the_run_all_command_of_its_benchmark():
    results = readme_table.load()
    for name, bench in results["benchmarks"].items():
        assert bench["command"] == f"bench/run_all.py --only {name}"
    lines = readme_table.block(results).splitlines()
    first = lines.index("| what | figure | command |") + 2
    table_rows = lines[first:lines.index("", first)]          # the main table, up to its blank line
    assert table_rows and all(r.rstrip(" |").endswith("`") and "bench/run_all.py --only" in r.split(" | ")[-1]
                              for r in table_rows)


def test_results_come_from_a_full_run_of_the_registry():
    results = readme_table.load()
    assert results["mode"] == "full"
    present = [b.name for b in run_all.BENCHMARKS if (ROOT / "bench" / b.script).exists()]
    assert set(present) <= set(results["benchmarks"])


def test_aggregate_takes_the_median_of_run_medians_and_their_spread():
    runs = [[{"key": "t", "unit": "ms", "what": "w", "samples": list(np.arange(1.0, 102.0))}],
            [{"key": "t", "unit": "ms", "what": "w", "samples": list(np.arange(3.0, 104.0))}],
            [{"key": "t", "unit": "ms", "what": "w", "samples": list(np.arange(2.0, 103.0))}]]
    f = run_all.aggregate(runs)["t"]
    assert (f["median"], f["median_low"], f["median_high"]) == (52.0, 51.0, 53.0)
    assert f["p95"] == np.percentile(np.arange(2.0, 103.0), 95)
    value = run_all.aggregate([[{"key": "a", "unit": "", "what": "w", "value": v}] for v in (0.9, 0.7, 0.8)])["a"]
    assert (value["median"], value["median_low"], value["median_high"]) == (0.8, 0.7, 0.9)
