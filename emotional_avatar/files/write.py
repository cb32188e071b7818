"""The one writer: a temp file beside the target, flush + fsync, then ``os.replace``.

A process killed while writing, or a disk that fills up, leaves the previous file whole (and at worst
a hidden ``.<name>.*.tmp`` beside it); a reader never sees half a file. The rename is atomic because
the temp file is in the target's own folder (same file system).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import OutputError
from .check import check_output


def _fsync_folder(folder: Path) -> None:
    """Make the rename itself durable (POSIX; Windows has no directory handles to sync)."""
    if os.name != "posix":
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w", inputs=(), what: str = "output", encoding="utf-8"):
    """Open a temp file beside ``path`` for writing; on a clean exit it replaces ``path``.

    Parameters
    ----------
    path : the file to (re)write.
    mode : ``"w"`` (text, ``encoding``) or ``"wb"``.
    inputs : the command's input paths; writing over one of them raises ``OutputError``.
    what : how messages name the output (e.g. ``"--out"``).

    Any error inside the block, or while writing, removes the temp file and keeps the previous
    ``path``; an ``OSError`` (disk full, permissions) comes out as a one-line ``OutputError``.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write writes new files only ('w' or 'wb'), not {mode!r}")
    target = check_output(path, inputs, what)
    try:
        fd, temp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": encoding})) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        _set_mode(temp, target)
        os.replace(temp, target)
    except OSError as exc:
        _remove(temp)
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}; the previous file is unchanged") from None
    except BaseException:
        _remove(temp)
        raise
    _fsync_folder(target.parent)


def write_bytes(path: str | os.PathLike, data: bytes, inputs=(), what: str = "output") -> None:
    """Write ``data`` to ``path`` atomically (see ``atomic_write``)."""
    with atomic_write(path, "wb", inputs, what) as handle:
        handle.write(data)


def write_text(path: str | os.PathLike, text: str, inputs=(), what: str = "output") -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see ``atomic_write``)."""
    with atomic_write(path, "w", inputs, what) as handle:
        handle.write(text)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, inputs=(), what: str = "output"):
    """A fresh path in a private temp folder beside ``path`` for writers that take a file name
    (Blender's save, OpenCV); on a clean exit the file written there replaces ``path``.

    The block must write the file; if it raises, or writes nothing, ``path`` is left as it was.
    Yields the temp path; the target is resolved and checked first (``check_output``).
    """
    target = check_output(path, inputs, what)
    try:
        folder = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"))
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    temp = folder / target.name
    try:
        yield temp
        if not temp.is_file():
            raise OutputError(f"{what} {path} was not written")
        with open(temp, "rb+") as handle:
            os.fsync(handle.fileno())
        _set_mode(temp, target)
        os.replace(temp, target)
        _fsync_folder(target.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}; the previous file is unchanged") from None
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def keep_backup(path: str | os.PathLike) -> Path | None:
    """Keep the current ``path`` as the first free ``<name>1``, ``<name>2``, ... (e.g. ``a.blend1``).

    Blender keeps one ``.blend1`` and rotates it on every save, so two saves lose the original; a
    backup made here is never overwritten. A copy (not a link, which a tool writing in place would
    change too): the file itself stays until the new one replaces it. Returns the backup, or None when
    there was no previous file.
    """
    target = Path(path)
    if not target.is_file():
        return None
    n = 1
    while (backup := target.with_name(f"{target.name}{n}")).exists() or backup.is_symlink():
        n += 1
    try:
        shutil.copy2(target, backup)
    except OSError as exc:
        _remove(str(backup))
        raise OutputError(f"cannot keep a backup of {path}: {exc.strerror or exc}") from None
    return backup


def _read_umask() -> int:
    mask = os.umask(0o22)
    os.umask(mask)
    return mask


_UMASK = _read_umask()     # once, at import: os.umask is process-wide and must not be flipped on a thread


def _set_mode(temp, target: Path) -> None:
    """The new file gets the old one's permissions, or the usual ones for a new file (mkstemp's are 0600)."""
    os.chmod(temp, target.stat().st_mode & 0o7777 if target.exists() else 0o666 & ~_UMASK)


def _remove(path: str) -> None:
    with contextlib.suppress(OSError):
        os.remove(path)
