"""Numeric options checked before any work: NaN, infinities, zero or negative counts give exit 2 and one line."""

from __future__ import annotations

import time

import pytest

from emotional_avatar.cli import main
from testdata import shared

SMILE = ("video", "smile_neutral_640x360.mp4")
CLASSES = ("neutral", "happy", "angry", "surprised", "sad")


def _recordings():
    photos = shared("faces", "labelled", "faceapi")
    return sum(([f"--{c}", str(photos / f"{c}.jpg")] for c in CLASSES), [])


def _cases(video: str, out: str):
    analyze = ["analyze", "--video", video, "--out", out]
    bake = ["bake", "--video", video, "--out", out + ".blend"]
    record = ["record", "--expression", "happy", "--video", video, "--out", out]
    calibrate = ["calibrate", *_recordings(), "--out", out]
    register = ["register", "--face", str(shared("meshes", "makehuman", "base", "base.obj")), "--default", "beard",
                "--out", out + ".obj"]
    return [
        (bake + ["--gain", "nan"], "--gain"), (bake + ["--gain", "inf"], "--gain"),
        (bake + ["--gain", "-1"], "--gain"), (bake + ["--key-tolerance", "nan"], "--key-tolerance"),
        (bake + ["--smoothing", "nan"], "--smoothing"), (bake + ["--mirror-mix", "inf"], "--mirror-mix"),
        (bake + ["--frame-start", "99999999"], "--frame-start"),
        (calibrate + ["--folds", "0"], "--folds"), (calibrate + ["--folds", "1"], "--folds"),
        (calibrate + ["--max-frames", "-5"], "--max-frames"), (calibrate + ["--max-frames", "0"], "--max-frames"),
        (analyze + ["--smooth", "--min-cutoff", "-1"], "--min-cutoff"),
        (analyze + ["--min-cutoff", "0"], "--min-cutoff"),
        (analyze + ["--smooth", "--beta", "nan"], "--beta"), (analyze + ["--beta", "-0.5"], "--beta"),
        (analyze + ["--max-frames", "-5"], "--max-frames"), (analyze + ["--sheet-frames", "0"], "--sheet-frames"),
        (analyze + ["--neutral-frames", "0"], "--neutral-frames"),
        (record + ["--start", "nan"], "--start"), (record + ["--start", "-1"], "--start"),
        (record + ["--end", "nan"], "--end"), (record + ["--start", "2", "--end", "1"], "--end"),
        (register + ["--conform", "nan"], "--conform"), (register + ["--conform=-inf"], "--conform"),
    ]


@pytest.mark.parametrize("index", range(len(_cases("v", "o"))))
def test_bad_numbers_are_one_line_before_any_work(index, tmp_path, capsys):
    out = tmp_path / "out"
    args, option = _cases(str(shared(*SMILE)), str(out))[index]
    start = time.perf_counter()
    assert main(args) == 2, args
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {option} must be"), lines
    assert time.perf_counter() - start < 5.0                  # refused up front, not after the work
    assert list(tmp_path.iterdir()) == []


def test_one_recording_for_all_five_classes_is_refused(tmp_path, capsys):
    folder = shared("faces", "labelled", "faceapi")
    args = ["calibrate", *sum(([f"--{c}", str(folder)] for c in CLASSES), []), "--out", str(tmp_path / "c.json")]
    assert main(args) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "same recording" in lines[0], lines
    link = tmp_path / "again"
    link.symlink_to(folder)
    args = ["calibrate", *_recordings()[:-1], str(link / "happy.jpg"), "--out", str(tmp_path / "c.json")]
    assert main(args) == 2 and "--sad and --happy are the same" in capsys.readouterr().err
    assert not (tmp_path / "c.json").exists()
