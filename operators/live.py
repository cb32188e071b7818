"""Live mode: a modal operator with a window-manager timer; the per-tick work is ``live_tick``.

Capture and analysis run on the worker of ``emotional_avatar.live.session.LiveSession``; the main
thread only applies the newest DriveFrame (shape-key values, the live key, the head rotation) and,
a few times a second, copies the preview pixels into the "EA Camera Preview" image.

At most one live session runs. It is kept in the job registry (``running``) rather than on the operator
because the file-load handlers, ``unregister()`` and interpreter exit must find and stop it even when
the operator's modal handler is gone; the registry also keeps a calibration off the webcam meanwhile.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections import deque

import bpy

from ..emotional_avatar.live.session import LiveSession
from . import running
from .adapters.camera_image import write_preview
from .adapters.live_avatar import LiveAvatar
from .adapters.job_status import publish_status
from .adapters.scene_settings import (adapts_neutral, analyzer_factory, live_drive_settings, live_drive_values,
                                      source_factory)
from .live_view import RedrawTimer
from .modal import (FAST_TICK, ModalJob, ModalJobOperator, StopJobOperator, add_app_handlers, end_modal,
                    remove_app_handlers, take)

TIMER_STEP = FAST_TICK
PANEL_REFRESH = 0.2                   # s between panel status updates (fps, latency)
# While live mode runs, threads hand over the GIL after 1 ms instead of Python's 5 ms: the worker's
# pure-Python stretches otherwise hold up a timer tick by up to 5 ms per hand-over (seen in
# bench/live_latency.py: tick p99 22 ms at 5 ms). Restored when live mode stops.
SWITCH_INTERVAL = 0.001


def _limit_blas_threads():
    """One BLAS thread while live mode runs; returns the limiter to restore (or None).

    The per-frame products are small (4328 x 300 by 300 x 3); OpenBLAS spreading them over threads that
    compete with the analysis worker made ``LiveAvatar.apply`` 16 ms instead of 0.8 ms (bpy 5.3, numpy 2,
    2 cores). threadpoolctl ships with scikit-learn.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return None
    return threadpool_limits(limits=1, user_api="blas")


class LiveRun(ModalJob):
    """A running live session: the worker session, the Blender avatar, the timer and the statistics."""

    def __init__(self, obj, session, avatar, show_preview: bool):
        super().__init__()
        self.obj_name = obj.name
        self.session = session
        self.avatar = avatar
        self.show_preview = show_preview
        self.started = time.perf_counter()
        self.applied = 0
        self.skipped = 0
        self.ticks = 0
        self.previews = 0
        self.latencies = deque(maxlen=600)      # s, capture -> mesh applied
        self.tick_seconds = deque(maxlen=600)   # s of main-thread work per tick
        self.applied_at = deque(maxlen=120)
        self._next_panel = 0.0
        self.last_report: tuple[str, str] | None = None   # the operator's final report (level, text)
        self.switch_interval = sys.getswitchinterval()      # restored on stop
        self.blas_limit = None
        self.redraws = None                 # RedrawTimer of the 3D views, while live


def active_run() -> LiveRun | None:
    return running.running(running.LIVE)


def start_live(context, obj) -> LiveRun:
    """Build the avatar's LiveAvatar, start the worker session; returns the run (registered as active)."""
    running.refuse(running.LIVE)          # one webcam user, one writer of the keys (before the costly start)
    settings = context.scene.emotional_avatar
    avatar = LiveAvatar(obj, live_drive_settings(settings))
    session = LiveSession(source_factory(settings), analyzer_factory(settings), avatar.driver,
                          preview_interval=0.2 if settings.show_preview else 0.0)
    run = LiveRun(obj, session, avatar, settings.show_preview)
    running.claim(running.LIVE, run)
    sys.setswitchinterval(min(SWITCH_INTERVAL, run.switch_interval))
    run.blas_limit = _limit_blas_threads()
    run.redraws = RedrawTimer()
    session.start()
    settings.live_running = True
    settings.live_neutral_adapted = 0 if adapts_neutral(settings) else -1
    settings.live_message = "starting the camera..."
    return run


def _update_drive_settings(driver, settings) -> None:
    """The panel's controls into the driver, as one new frozen DriveSettings (the worker's step reads
    ``driver.settings`` once per frame: it never sees half an update)."""
    now = driver.settings
    wanted = live_drive_values(settings)
    if any(getattr(now, name) != value for name, value in wanted.items()):
        driver.settings = dataclasses.replace(now, **wanted)


def live_tick(run: LiveRun, scene) -> str:
    """One timer tick on the main thread: apply the newest result, maybe the preview; returns the state.

    "RUNNING", or "ENDED" (the source ran out) / "LOST" (the source failed: ``run.session.error``) once
    every result has been applied.
    """
    t0 = time.perf_counter()
    settings = scene.emotional_avatar
    _update_drive_settings(run.avatar.driver, settings)
    session = run.session
    state = session.state
    result, skipped = session.latest_result()
    run.ticks += 1
    if result is not None:
        run.avatar.apply(result.drive)
        done = time.perf_counter()
        run.latencies.append(done - result.captured)
        run.applied_at.append(done)
        run.applied += 1
        run.skipped += skipped
    if run.show_preview:
        preview = session.latest_preview()
        if preview is not None:
            write_preview(*preview)
            run.previews += 1
    now = time.perf_counter()
    if now >= run._next_panel:
        run._next_panel = now + PANEL_REFRESH
        publish_status(run, settings, result)
    run.tick_seconds.append(time.perf_counter() - t0)
    if result is None and state in ("ended", "lost", "stopped"):
        return {"ended": "ENDED", "lost": "LOST", "stopped": "ENDED"}[state]
    return "RUNNING"


def stop_live(restore: bool = True, at_exit: bool = False) -> LiveRun | None:
    """Stop the active session: worker and capture threads joined, camera released, timer removed.

    ``restore`` puts the avatar back to neutral (skipped when its data may already be gone); ``at_exit``:
    Blender is quitting, its windows are going and need no event.
    """
    run = take(running.LIVE)
    if run is None:
        return None
    run.session.stop()
    sys.setswitchinterval(run.switch_interval)
    if run.blas_limit is not None:
        run.blas_limit.restore_original_limits()
    if run.redraws is not None:
        run.redraws.remove()
    end_modal(run, at_exit)
    if restore:
        try:
            run.avatar.restore()
        except ReferenceError:           # the object was deleted meanwhile
            pass
    try:
        settings = bpy.context.scene.emotional_avatar
        settings.live_running = False
        if run.session.error:
            settings.live_message = f"stopped: {run.session.error}"
    except AttributeError:               # no scene (exit) or properties already unregistered
        pass
    return run


class AVATAR_OT_live(ModalJobOperator):
    """Mirror the capture source on the active avatar in real time (Esc or Stop ends it)"""

    bl_idname = "avatar.live"
    bl_label = "Start Live"

    kind = running.LIVE
    timer_step = TIMER_STEP

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if active_run() is not None:
            cls.poll_message_set("Live mode is already running")
            return False
        if running.running(running.BAKE) is not None:
            cls.poll_message_set("A bake is running: wait for it or cancel it")
            return False
        if obj is None or obj.type != 'MESH' or "emotional_avatar_rig" not in obj:
            cls.poll_message_set("Select an avatar that has been set up (Avatar Set-up)")
            return False
        return True

    def run(self, context):
        self.start_modal(context, start_live(context, context.active_object))
        self.report({'INFO'}, "Live mode started (Esc to stop)")
        return {'RUNNING_MODAL'}

    def stop_job(self):
        stop_live()

    def _finish(self, run, level, text):
        run.last_report = (level, text)
        self.report({level}, text)

    def escape(self, context, run):
        stop_live()
        self._finish(run, 'INFO', "Live mode stopped")
        return {'CANCELLED'}

    def tick(self, context, run):
        try:
            state = live_tick(run, context.scene)
        except Exception as exc:  # noqa: BLE001 - a failing tick must stop the session, not leave it running
            stop_live()
            self._finish(run, 'ERROR', f"Live mode stopped: {exc}")
            if self.raise_errors:
                raise
            return {'CANCELLED'}
        if state == "LOST":
            session = run.session
            stop_live()
            where = ", the source was lost" if session.error_stage == "source" else ""
            self._finish(run, 'ERROR', f"Live mode stopped{where}: {session.error}")
            return {'CANCELLED'}
        if state == "ENDED":
            stop_live()
            self._finish(run, 'INFO', f"Live mode ended with the source ({run.applied} frames)")
            return {'FINISHED'}
        return {'PASS_THROUGH'}


class AVATAR_OT_live_stop(StopJobOperator):
    """Stop live mode and release the camera"""

    bl_idname = "avatar.live_stop"
    bl_label = "Stop Live"

    kind = running.LIVE

    def run(self, context):
        run = stop_live()
        self.report({'INFO'}, f"Live mode stopped after {run.applied} frames")
        return {'FINISHED'}


@bpy.app.handlers.persistent
def _stop_before_load(*_):
    stop_live(restore=True)               # before the file goes: the avatar is still valid


@bpy.app.handlers.persistent
def _stop_after_load(*_):
    stop_live(restore=False)


@bpy.app.handlers.persistent
def _suspend_before_save(*_):
    """No file keeps live mode's drivers: removed before the save, added again by the next frame."""
    run = active_run()
    if run is not None:
        try:
            run.avatar.suspend_live_channels()
        except ReferenceError:           # the avatar was deleted meanwhile
            pass


def _stop_at_exit():
    stop_live(restore=False, at_exit=True)


classes = (AVATAR_OT_live, AVATAR_OT_live_stop)
HANDLERS = (("load_pre", _stop_before_load), ("load_post", _stop_after_load), ("save_pre", _suspend_before_save))


def register():
    add_app_handlers(HANDLERS, _stop_at_exit)


def unregister():
    stop_live()
    remove_app_handlers(HANDLERS, _stop_at_exit)
