"""docs/recognition.md's generated figures (bench/sections/recognition.py) follow bench/summary.json."""

import copy
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import readme_table  # noqa: E402
from sections import recognition  # noqa: E402


def test_the_report_match_count_and_its_exceptions_come_from_the_figures():
    results = copy.deepcopy(readme_table.load())
    before = recognition.report_match(results)
    figures = results["benchmarks"]["recognition_videos"]["figures"]
    held = figures["smile_neutral_halves_heldout"]
    held["median"] = held["median_low"] = held["median_high"] = figures["smile_neutral_halves_report"]["median"] - 0.2
    after = recognition.report_match(results)
    tracked = lambda text: int(text.split(" of ")[0])        # noqa: E731
    assert tracked(after) == tracked(before) - 1
    assert "smile_neutral halves, report" in after


def test_a_missing_recognition_figure_is_said_not_shown():
    results = copy.deepcopy(readme_table.load())
    results["benchmarks"]["recognition_sessions"]["figures"].pop("smile_neutral_another_light_adapt_on")
    block = readme_table.render("recognition", results)
    assert "not in this run (recognition_sessions.smile_neutral_another_light_adapt_on missing)" in block
    results["benchmarks"].pop("recognition_photos")
    assert "(not in this run: recognition_photos." in readme_table.render("recognition_photo_modes", results)
