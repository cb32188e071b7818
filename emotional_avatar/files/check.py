"""Output paths checked before any work: the folder exists and takes files, the target is none of the inputs."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from ..errors import OutputError


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """True when ``a`` and ``b`` name one file (after resolving links; hard links compare by inode)."""
    a, b = Path(a).resolve(), Path(b).resolve()
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_output(path: str | os.PathLike, inputs=(), what: str = "--out") -> Path:
    """Raise ``OutputError`` unless ``path`` can be written as a new file; returns it resolved.

    Refused: a target that is a folder or a read-only file, a parent folder that is missing or takes
    no new file (tried with a temp file, which also catches read-only mounts even for root), and a
    target that is one of ``inputs`` (paths; ``None`` entries are skipped).
    """
    target = Path(path)
    for source in inputs:
        if source is not None and Path(source).exists() and same_file(target, source):
            raise OutputError(f"{what} {target} is one of the inputs; write to another file")
    resolved = target.resolve()
    if resolved.is_dir():
        raise OutputError(f"{what} {target} is a folder, not a file")
    parent = resolved.parent
    if not parent.is_dir():
        raise OutputError(f"{what} {target}: the folder {parent} does not exist")
    if resolved.exists() and not resolved.stat().st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH):
        raise OutputError(f"{what} {target} is read-only")
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=f".{resolved.name}.", suffix=".check"):
            pass
    except OSError as exc:
        raise OutputError(f"{what} {target}: cannot write in {parent} ({exc.strerror or exc})") from None
    return resolved


def check_outputs(outputs: dict, inputs=()) -> dict:
    """``check_output`` for each ``{option: path}`` (``None`` skipped), and no two outputs the same file.

    Returns ``{option: resolved path}`` for the paths given.
    """
    checked = {}
    for what, path in outputs.items():
        if path is None:
            continue
        resolved = check_output(path, inputs, what)
        for other, seen in checked.items():
            if seen == resolved:
                raise OutputError(f"{what} and {other} are the same file: {path}")
        checked[what] = resolved
    return checked
