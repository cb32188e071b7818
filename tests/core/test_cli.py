"""The CLI as a pipeline user runs it: a subprocess, exit codes, one-line errors."""

import re
import subprocess
import sys

import pytest

from testdata import ROOT
from emotional_avatar.cli import COMMANDS


def run_cli(*args, env=None):
    import os

    full_env = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-m", "emotional_avatar", *args], cwd=ROOT,
                          capture_output=True, text=True, env=full_env, timeout=600)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(command):
    result = run_cli(command, "--help")
    assert result.returncode == 0 and "usage:" in result.stdout


def test_info_lists_versions_and_models():
    result = run_cli("info")
    assert result.returncode == 0
    assert "numpy" in result.stdout
    for model in ("face_detector", "face_landmarks", "expression_net_manifest", "expression_net_weights"):
        assert re.search(rf"model {model} +found", result.stdout), model


def test_unknown_command_fails():
    assert run_cli("frobnicate").returncode != 0


def test_demo_without_setup_is_one_clear_line(tmp_path):
    result = run_cli("demo", "--out", str(tmp_path / "out"), env={"EMOTIONAL_AVATAR_DATA": str(tmp_path)})
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "run set-up first" in lines[0]
    assert not (tmp_path / "out").exists()


def test_demo_rejects_bad_options(tmp_path):
    result = run_cli("demo", "--out", str(tmp_path), "--samples", "0")
    assert result.returncode == 2 and "--samples" in result.stderr


def test_bake_and_record_refuse_bad_input_in_one_line(tmp_path):
    from testdata import shared

    video = shared("video", "smile_neutral_640x360.mp4")
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(video.read_bytes()[:20_000])                 # a truncated, undecodable copy
    cases = [
        ("bake", "--video", str(tmp_path / "missing.mp4"), "--out", str(tmp_path / "o.blend")),
        ("bake", "--video", str(video), "--out", str(tmp_path / "o.txt")),
        ("bake", "--video", str(broken), "--out", str(tmp_path / "o.blend")),
        ("bake", "--video", str(video), "--blend", str(tmp_path / "none.blend"), "--out", str(tmp_path / "o.blend")),
        ("bake", "--video", str(video), "--network-every", "0", "--out", str(tmp_path / "o.blend")),
        ("record", "--expression", "happy", "--video", str(broken), "--out", str(tmp_path / "s.json")),
    ]
    for args in cases:
        result = run_cli(*args)
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2, (args, result.stderr[-800:])
        assert lines[-1].startswith("error: "), (args, lines[-3:])
    assert not (tmp_path / "o.blend").exists() and not (tmp_path / "s.json").exists()
