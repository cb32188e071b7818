"""What the command line shows: one line per stage, a progress line, a summary; Blender's own output
goes to a log file unless ``--verbose``.

Blender (Cycles' "Fra: ... Sample n/24", "Saved: ...", EGL warnings) writes to file descriptors 1 and 2
from C, so ``sys.stdout`` redirection cannot catch it: ``native_output_to`` points the descriptors at the
log and gives the console a duplicate of the real terminal instead.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from pathlib import Path


class Console:
    """Stage lines, an in-place progress line (terminals only) and a final summary.

    ``stream`` is where the user looks; ``verbose`` passes every detail line through too.
    """

    def __init__(self, stream=None, verbose: bool = False):
        self.stream = stream or sys.stdout
        self.verbose = verbose
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._progress_shown = False
        self._last_draw = 0.0

    def line(self, text: str) -> None:
        """A line the user should always see."""
        self._clear_progress()
        print(text, file=self.stream, flush=True)

    def detail(self, text: str) -> None:
        """A line shown only with ``--verbose``."""
        if self.verbose:
            self.line(text)

    def progress(self, label: str, done: int, total: int) -> None:
        """Redraw ``label: done/total`` in place, at most 10 times a second; nothing when not a terminal."""
        now = time.monotonic()
        if not self._tty or (now - self._last_draw < 0.1 and done < total):
            return
        self._last_draw = now
        percent = 100 * done / total if total else 0
        self.stream.write(f"\r{label}: {done}/{total} ({percent:.0f}%)\x1b[K")
        self.stream.flush()
        self._progress_shown = True

    def _clear_progress(self) -> None:
        if self._progress_shown:
            self.stream.write("\r\x1b[K")
            self._progress_shown = False

    def files(self, paths) -> None:
        """The files written, with their sizes."""
        for path in paths:
            path = Path(path)
            size = path.stat().st_size if path.exists() else 0
            self.line(f"  {path}  {_size(size)}")


def _size(count: int) -> str:
    for unit in ("B", "KB", "MB", "GB"):
        if count < 1024 or unit == "GB":
            return f"{count:.0f} {unit}" if unit == "B" else f"{count:.1f} {unit}"
        count /= 1024
    return f"{count} B"


@contextlib.contextmanager
def native_output_to(log_path: Path | None):
    """Send everything written to fds 1 and 2 (Python's and Blender's C output) to ``log_path``.

    Yields a text stream on the original stdout for the console. ``log_path=None`` redirects nothing.
    The descriptors are restored even when the body raises, so errors and tracebacks reach the terminal.
    """
    if log_path is None:
        yield sys.stdout
        return
    log_path = Path(log_path)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    terminal = os.fdopen(os.dup(saved[0]), "w", buffering=1)
    with open(log_path, "wb") as log:
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            yield terminal
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            terminal.close()


def default_log(command: str) -> Path:
    """Where a command's Blender output goes by default: the user's cache folder, one file per command."""
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "emotional-avatar" / f"{command}.log"


def add_output_options(parser, log_default: str) -> None:
    """``--verbose`` and ``--log`` for commands that run Blender."""
    parser.add_argument("--verbose", action="store_true",
                        help="show Blender's own output (render progress, saves) and every detail line")
    parser.add_argument("--log", type=Path, default=None,
                        help=f"file for Blender's own output when not --verbose (default: {log_default})")


@contextlib.contextmanager
def blender_console(verbose: bool, log_path: Path):
    """A Console on the terminal while Blender's output goes to ``log_path`` (nothing moved if ``verbose``).

    If the body fails, the console says where Blender's output went, so its own messages are not lost.
    """
    start = time.perf_counter()
    with native_output_to(None if verbose else log_path) as terminal:
        console = Console(terminal, verbose)
        try:
            yield console
        except BaseException:
            if not verbose:
                console.line(f"Blender's output: {log_path}")
            raise
        console.line(f"done in {time.perf_counter() - start:.0f} s" +
                     ("" if verbose else f"; Blender's output: {log_path}"))
