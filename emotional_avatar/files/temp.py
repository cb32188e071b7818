"""A private temp folder for files that have nowhere else to go (the calibration of an unsaved .blend).

A fixed name in the shared temp folder can be planted by another user (a symlink the write would follow)
and is shared by two unsaved files; here the folder is the user's own (mode 0700, not a link, checked)
and each file gets a fresh name created exclusively (``O_EXCL``), so nothing is followed or overwritten.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path


def _is_private(folder: Path) -> bool:
    """A real folder (not a link), owned by this user, that no one else can enter."""
    try:
        info = folder.lstat()
    except OSError:
        return False
    owned = not hasattr(os, "getuid") or info.st_uid == os.getuid()
    return stat.S_ISDIR(info.st_mode) and owned and (os.name != "posix" or info.st_mode & 0o077 == 0)


def private_temp_dir(name: str = "emotional_avatar") -> Path:
    """``<temp>/<name>-<user>``, made 0700 if missing; a fresh ``mkdtemp`` folder if that name is taken by
    anything but the user's own private folder (a planted link or someone else's folder)."""
    user = os.getuid() if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    folder = Path(tempfile.gettempdir()) / f"{name}-{user}"
    try:
        folder.mkdir(mode=0o700)
    except FileExistsError:
        pass
    except OSError:
        return Path(tempfile.mkdtemp(prefix=f"{name}-"))
    if _is_private(folder):
        return folder
    return Path(tempfile.mkdtemp(prefix=f"{name}-"))


def unique_temp_file(prefix: str, suffix: str, name: str = "emotional_avatar") -> Path:
    """A new, empty file with a unique name in ``private_temp_dir(name)`` (created with ``O_EXCL``)."""
    fd, path = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=private_temp_dir(name))
    os.close(fd)
    return Path(path)
