"""The command line's console: Blender's C-level output to a log, one progress line on terminals."""

import io
import subprocess
import sys

from testdata import ROOT

CHILD = r"""
import os, sys
from pathlib import Path
from emotional_avatar.cli.console import blender_console
log = Path(sys.argv[1])
try:
    with blender_console(False, log) as console:
        os.write(1, b"Fra:1 Sample 3/24\n")          # as Blender's C code writes: straight to the descriptors
        os.write(2, b"EGL Error (0x3009)\n")
        print("a python print")
        console.line("stage one (1.0 s)")
        if len(sys.argv) > 2:
            raise RuntimeError("midway")
except RuntimeError:
    print("after the failure", flush=True)
"""


def _run(tmp_path, *extra):
    log = tmp_path / "blender.log"
    result = subprocess.run([sys.executable, "-c", CHILD, str(log), *extra], cwd=ROOT,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return result, log.read_text()


def test_native_output_goes_to_the_log_and_the_console_to_the_terminal(tmp_path):
    result, log = _run(tmp_path)
    assert result.stdout.splitlines()[0] == "stage one (1.0 s)"
    assert "done in" in result.stdout and str(tmp_path / "blender.log") in result.stdout
    assert "Sample" not in result.stdout + result.stderr and "EGL" not in result.stderr
    assert "Fra:1 Sample 3/24" in log and "EGL Error" in log and "a python print" in log


def test_a_failure_names_the_log_and_restores_the_terminal(tmp_path):
    result, log = _run(tmp_path, "fail")
    assert f"Blender's output: {tmp_path / 'blender.log'}" in result.stdout
    assert "after the failure" in result.stdout and "after the failure" not in log


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_redraws_one_line_on_a_terminal_and_nothing_in_a_log():
    from emotional_avatar.cli.console import Console

    terminal = _Terminal()
    console = Console(terminal)
    for done in range(1, 101):
        console.progress("baking", done, 100)
    console.line("baked 100 frames")
    text = terminal.getvalue()
    assert text.count("\n") == 1 and text.endswith("baked 100 frames\n")
    assert "\rbaking: 100/100 (100%)" in text and "\r\x1b[K" in text          # last state shown, then cleared
    piped = io.StringIO()
    Console(piped).progress("baking", 5, 10)
    assert piped.getvalue() == ""


def test_analyze_shows_one_progress_line_on_a_terminal(tmp_path):
    """On a terminal a long video shows its progress in place; piped (a CI log), only the summary."""
    import os
    import pty

    from testdata import shared

    command = [sys.executable, "-m", "emotional_avatar", "analyze", "--video",
               str(shared("video", "smile_neutral_640x360.mp4")), "--out", str(tmp_path / "r.json")]
    leader, follower = pty.openpty()
    child = subprocess.Popen(command, cwd=ROOT, stdout=follower, stderr=subprocess.PIPE)
    os.close(follower)
    output = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:                       # the child closed the terminal
            break
        if not chunk:
            break
        output += chunk
    assert child.wait(timeout=120) == 0, child.stderr.read()
    text = output.decode()
    assert "\ranalyzing: 72/72 (100%)" in text and "72 frames (video)" in text
    assert text.count("\n") == 2                                  # the summary and "wrote ...", nothing else
    piped = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert "analyzing" not in piped.stdout and len(piped.stdout.splitlines()) == 2
