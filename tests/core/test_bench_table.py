"""The generated blocks of README.md and docs/*.md are exactly what bench/readme_table.py makes from the committed
bench/summary.json, and the summary renders them as a full run's results do."""

import copy
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import readme_table  # noqa: E402
import run_all  # noqa: E402


def test_every_block_appears_once_over_the_documents_and_equals_the_generated_one():
    results = readme_table.load()
    placed = readme_table.placement()
    assert sorted(placed) == sorted(readme_table.blocks() | readme_table.inlines()), \
        "each renderer's block or inline figure appears in README.md or a docs/*.md page"
    assert all(len(paths) == 1 for paths in placed.values()), {n: p for n, p in placed.items() if len(p) > 1}
    for name, (path,) in placed.items():
        text = path.read_text()
        if name in readme_table.blocks():
            assert text.count(readme_table.begin_marker(name)) == 1 and text.count(readme_table.end_marker(name)) == 1
        else:
            assert text.count(readme_table.inline_begin(name)) == 1 and text.count(readme_table.inline_end(name)) == 1
    assert not readme_table.stale_documents(results), "stale blocks: run python bench/readme_table.py"


def test_a_figure_that_drifts_from_the_summary_makes_its_document_stale():
    results = copy.deepcopy(readme_table.load())
    placed = readme_table.placement()
    figure = results["benchmarks"]["speed"]["figures"]["facemesh_ms"]
    figure["median"] *= 1.5                                # docs/architecture.md quotes it inline
    (path,) = placed["facemesh_pass"]
    assert "facemesh_pass" in readme_table.stale(path.read_text(), results)
    heads = copy.deepcopy(readme_table.load())
    heads["benchmarks"]["foreign_heads"]["figures"]["mask_ks"]["median"] = 0.4
    stale = readme_table.stale_documents(heads)          # only the page that quotes it, in its table and its text
    assert stale == {"docs/foreign_heads.md": ["expressions_heads", "expressions_mask_ks"]}
    readme = copy.deepcopy(readme_table.load())
    readme["benchmarks"]["test_run"]["figures"]["total_s"]["median"] = 3600.0
    assert readme_table.stale_documents(readme) == {"README.md": ["test_total"], "docs/testing.md": ["test_durations"]}


def test_the_summary_keeps_only_what_the_documents_read_and_renders_them_alike():
    summary = readme_table.load()
    quoted = readme_table.quoted(summary)
    for name, bench in summary["benchmarks"].items():
        assert set(bench["figures"]) == set(quoted[name]), f"{name}: the summary keeps a figure no document reads"
    again = readme_table.summarise(summary)               # asserts that every block renders alike
    assert again == summary, "bench/summary.json is not what readme_table.summarise gives: re-summarise"


def test_a_block_whose_figure_is_missing_says_so_instead_of_keeping_a_number():
    results = copy.deepcopy(readme_table.load())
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


def test_a_partial_run_without_full_results_keeps_the_others_from_the_committed_summary(tmp_path):
    """`run_all.py --only speed` on a fresh clone (no build/bench/results.json): the other benchmarks keep their
    figures from bench/summary.json and their sections of RESULTS.md; the documents still render."""
    summary = readme_table.load()
    rows = [[{"key": "facemesh_ms", "unit": "ms", "what": "one FaceMesh pass", "samples": [7.4, 7.5, 7.6]}]]
    speed = {**summary["benchmarks"]["speed"], "figures": run_all.aggregate(rows)}
    new = {"mode": "full", "machine": {**summary["machine"], "loadavg_end": [0.0, 0.0, 0.0]}, "seconds": 30.0,
           "benchmarks": {"speed": speed}}
    merged = run_all.merge_previous(copy.deepcopy(new), tmp_path / "absent.json", fallback=readme_table.SUMMARY)
    assert set(merged["benchmarks"]) == set(summary["benchmarks"])
    assert not merged["benchmarks"]["speed"].get("from_summary")
    assert all(b["from_summary"] for n, b in merged["benchmarks"].items() if n != "speed")
    assert merged["reruns"][-1]["benchmarks"] == ["speed"]
    previous = run_all.RESULTS_MD.read_text()
    markdown = run_all.results_markdown(merged, previous)
    kept = run_all.sections_of(previous)
    assert "\n".join(kept["deform"]) in markdown                  # carried over as it was
    assert "\n".join(kept["speed"]) not in markdown and "| `facemesh_ms` | median 7.50 ms" in markdown
    resummarised = readme_table.summarise(merged)
    assert "7.50 ms a FaceMesh pass" in readme_table.render("facemesh_pass", resummarised)
    assert readme_table.render("recognition", resummarised) == readme_table.render("recognition", summary)
