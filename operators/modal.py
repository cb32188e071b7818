"""The lifecycle that every modal job shares: live mode, a calibration, a modal bake.

A job is started by its operator, which adds a window-manager timer and a modal handler; the job itself
is kept in the job registry (running.py), because the file-load handlers, ``unregister()`` and
interpreter exit must find and stop it even when the operator's handler is gone. Stopping a job always
takes it out of the registry first, then ends its worker (each job its own way), then removes the timer
and lets the orphaned modal handler end. Each job's module keeps only what differs: its start, its tick,
its worker's stop and the texts it reports.
"""

from __future__ import annotations

import atexit

import bpy

from . import running
from .base import AvatarOperator

FAST_TICK = 1.0 / 60.0                # s; live mode ticks faster than the camera so a result waits < 17 ms


class ModalJob:
    """What the lifecycle needs of a running job: its timer and its modal operator (while its handler exists)."""

    def __init__(self):
        self.timer = None
        self.operator = None


def take(kind: str):
    """The running job of ``kind``, taken out of the registry (None when none runs): a stop's first step."""
    job = running.running(kind)
    if job is not None:
        running.release(kind, job)
    return job


def end_modal(job: ModalJob, at_exit: bool = False) -> None:
    """Remove the job's timer and let its modal handler end. ``at_exit``: Blender is quitting, its windows
    are going and need no event."""
    if job.timer is not None:
        try:
            bpy.context.window_manager.event_timer_remove(job.timer)
        except (ReferenceError, AttributeError, RuntimeError):
            pass
        job.timer = None
    if job.operator is not None:         # its handler may still wait for an event
        job.operator = None
        if not at_exit:
            end_orphaned_modal_handlers()


class ModalJobOperator(AvatarOperator):
    """The operator of a modal job of ``kind``: timer and handler added by ``start_modal``; each timer event
    goes to ``tick``, Esc to ``escape``; ``stop_job`` ends the job (also when Blender cancels the operator)."""

    kind = ""
    timer_step = 0.1

    def stop_job(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def tick(self, context, job) -> set[str]:  # pragma: no cover - overridden
        raise NotImplementedError

    def escape(self, context, job) -> set[str]:  # pragma: no cover - overridden
        raise NotImplementedError

    def start_modal(self, context, job: ModalJob) -> set[str]:
        wm = context.window_manager
        job.timer = wm.event_timer_add(self.timer_step, window=context.window)
        job.operator = self
        wm.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        job = running.running(self.kind)
        if job is None or job.operator is not self:
            return {'CANCELLED'}              # stopped by the Stop button, a file load or disabling
        if event.type == 'ESC' and event.value == 'PRESS':
            return self.escape(context, job)
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        return self.tick(context, job)

    def cancel(self, context):
        self.stop_job()


class StopJobOperator(AvatarOperator):
    """The Stop / Cancel button of a job of ``kind``: enabled while one runs."""

    kind = ""

    @classmethod
    def poll(cls, context):
        return running.running(cls.kind) is not None


def end_orphaned_modal_handlers(seconds: float = 0.5) -> None:
    """Give every window an event soon, so a stopped modal operator's handler ends before it is reused.

    A modal operator stopped from outside (Stop, a file load, disabling the extension) keeps its window
    handler until an event reaches it. When the extension is disabled its class goes away at once, and if
    no event came first (a Preferences window has the mouse, say), adding the next modal handler after
    re-enabling crashed Blender 4.3 (seen in tests/real_blender). A window timer sends that event; an app
    timer, which outlives the extension's classes, removes it again.
    """
    try:
        wm = bpy.context.window_manager
        timers = [wm.event_timer_add(0.05, window=window) for window in wm.windows] if wm is not None else []
    except (AttributeError, ReferenceError, RuntimeError):     # no window manager (exit)
        return
    if not timers:
        return

    def remove_timers():
        for timer in timers:
            try:
                wm.event_timer_remove(timer)
            except (ReferenceError, RuntimeError, ValueError):
                pass
        return None                      # run once
    bpy.app.timers.register(remove_timers, first_interval=seconds)


def add_app_handlers(handlers, at_exit=None) -> None:
    """Append ``(handler list name, function)`` pairs to ``bpy.app.handlers`` (and an atexit hook)."""
    for name, handler in handlers:
        getattr(bpy.app.handlers, name).append(handler)
    if at_exit is not None:
        atexit.register(at_exit)


def remove_app_handlers(handlers, at_exit=None) -> None:
    """Undo ``add_app_handlers``; safe when some were never added."""
    if at_exit is not None:
        atexit.unregister(at_exit)
    for name, handler in handlers:
        if handler in getattr(bpy.app.handlers, name):
            getattr(bpy.app.handlers, name).remove(handler)
