"""The one registry of running jobs (live mode, bake, calibration, Avatar Set-up), under one rule.

Each kind of job names what it uses: the webcam (live mode, calibration) and the avatar's keys (live mode,
bake, set-up). A job starts only when no running job uses any of the same, so two jobs never open one
webcam or write the same keys; the error names the job in the way and how to end it. Module state, not
operator state: a running job must be found from handlers (file load, unregister, exit) and from panels.
Each job's own module stops it on file load, unregister and exit, and releases it here.
"""

from __future__ import annotations

from ..emotional_avatar.errors import AvatarError

LIVE, BAKE, CALIBRATION, SETUP = "live mode", "a bake", "a calibration", "Avatar Set-up"
USES = {LIVE: {"webcam", "keys"}, CALIBRATION: {"webcam"}, BAKE: {"keys"}, SETUP: {"keys"}}
HOW_TO_END = {LIVE: "stop it", CALIBRATION: "stop it", BAKE: "wait for it or cancel it", SETUP: "wait for it"}

_running: dict[str, object] = {}


def running(kind: str):
    """The running job of ``kind``, or None."""
    return _running.get(kind)


def refuse(kind: str) -> None:
    """Raise AvatarError when a running job shares what ``kind`` uses (before any costly start-up)."""
    for other in _running:
        if other == kind or USES[other] & USES[kind]:
            what = " and ".join(sorted(USES[other] & USES[kind])) or "everything"
            raise AvatarError(f"{other} is running and uses the {what}: {HOW_TO_END[other]} first")


def claim(kind: str, job) -> None:
    """Register ``job`` as the running ``kind``; refuse when a running job shares what it uses."""
    refuse(kind)
    _running[kind] = job


def release(kind: str, job=None) -> None:
    """Forget the running ``kind`` (only if it is ``job``, when given)."""
    if job is None or _running.get(kind) is job:
        _running.pop(kind, None)
