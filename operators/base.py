"""The one base class every Emotional Avatar operator uses: errors become reports, not crashes."""

from __future__ import annotations

import atexit
import logging

import bpy

log = logging.getLogger(__name__)


class AvatarOperator(bpy.types.Operator):
    """Runs ``run(context)``; a failure is reported and the operator cancels.

    Blender's undo system restores the scene for ``{'UNDO'}`` operators that cancel, so a
    failed operator leaves the scene as it was. Tests set ``raise_errors = True`` to see tracebacks.
    """

    raise_errors = False

    def run(self, context) -> set[str]:  # pragma: no cover - overridden
        raise NotImplementedError

    def execute(self, context):
        return self.guarded(self.run, context)

    def guarded(self, step, context):
        """``step(context)`` with the failure policy: report, log, cancel (modal steps use it too)."""
        try:
            return step(context)
        except Exception as exc:  # noqa: BLE001 - every failure must become a report
            log.exception("%s failed", self.bl_idname)
            self.report({'ERROR'}, f"{self.bl_label} failed: {exc}")
            if self.raise_errors:
                raise
            return {'CANCELLED'}


def active_mesh(context):
    """The active object if it is a mesh, else None."""
    obj = context.active_object
    return obj if obj is not None and obj.type == 'MESH' else None


class ActiveMeshPoll:
    """Mixin: the operator needs an active mesh."""

    @classmethod
    def poll(cls, context):
        return active_mesh(context) is not None


class SetUpAvatarPoll:
    """Mixin: the operator needs an active mesh that Avatar Set-up has prepared."""

    @classmethod
    def poll(cls, context):
        obj = active_mesh(context)
        return obj is not None and "emotional_avatar_rig" in obj


class WhileRunningPoll:
    """Poll mixin for the Stop / Cancel operators: enabled while ``running()`` finds a running job.

    Set ``running`` to the module's ``active_...`` function as a staticmethod.
    """

    running = staticmethod(lambda: None)

    @classmethod
    def poll(cls, context):
        return cls.running() is not None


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


def avatar_of(context):
    """The avatar head for the active object: itself, or the face an active accessory is bound to."""
    obj = context.active_object
    if obj is not None and obj.parent is not None and "emotional_avatar_binding" in obj:
        return obj.parent
    return obj if obj is not None and obj.type == 'MESH' else None
