"""The CLI as a pipeline user runs it: a subprocess, exit codes, one-line errors."""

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
    assert "numpy" in result.stdout and "model face_landmarks  found" in result.stdout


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
