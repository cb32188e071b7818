"""Bake Video: synchronous for scripts (EXEC), modal from the UI (INVOKE) with the work on a thread.

Both paths are ``bake_writer.bake_video``'s two halves: ``analyze_for_bake`` (analysis and the per-frame step,
pure array work) then ``write_bake`` (keyframes, main thread). The modal path runs the first half on
the "emotional-avatar-bake" thread while a window-manager timer shows progress; Esc or Cancel sets
the run's cancel event. Nothing touches Blender data before the whole video is analyzed, so a
cancelled or failed bake leaves the scene as it was.

At most one bake runs, kept in the job registry (``running``) for the reason live.py gives: file-load
handlers, ``unregister()`` and interpreter exit must find and stop it without the operator.
"""

from __future__ import annotations

import threading
import time

import bpy
from bpy.props import BoolProperty, FloatProperty, IntProperty, StringProperty

from ..emotional_avatar.capture import open_source
from ..emotional_avatar.errors import AvatarError, InvalidInputError
from ..properties import landmark_crop_shifts, network_every
from . import running
from ..emotional_avatar.animation.bake import analyze_for_bake
from .adapters.bake_writer import bake_video, write_bake
from .adapters.live_avatar import LiveAvatar, bake_driver, preparation_jobs
from .adapters.job_status import baked_text, publish_progress
from .adapters.scene_settings import drive_settings
from .base import SetUpAvatarPoll
from .modal import ModalJob, ModalJobOperator, StopJobOperator, add_app_handlers, end_modal, remove_app_handlers, take

TIMER_STEP = 0.1                      # s; progress needs no more, and the finish waits at most this
JOIN_TIMEOUT = 10.0                   # s; a basis fit in progress cannot be interrupted
CANCELLED = "Bake cancelled: nothing was written"


class BakeRun(ModalJob):
    """A running modal bake: the worker, its inputs and results, the timer and the progress."""

    def __init__(self, obj, scene, source, make_analyzer, driver, jobs, settings, frame_start: int):
        super().__init__()
        self.obj_name, self.scene_name = obj.name, scene.name
        self.source, self.make_analyzer, self.driver, self.jobs = source, make_analyzer, driver, jobs
        self.settings, self.frame_start = settings, frame_start
        self.cancel = threading.Event()
        self.done = 0
        self.total = max(int(getattr(source, "frame_count", 0) or 0), 1)
        self.report = None                # the analyzed BakeReport, when the worker succeeded
        self.analyzer = None              # the worker's ExpressionAnalyzer, once made
        self.error: BaseException | None = None
        self.started = time.perf_counter()
        self.thread = threading.Thread(target=self._work, name="emotional-avatar-bake", daemon=True)

    def _progress(self, done: int, total: int) -> None:
        self.done, self.total = done, total

    def _work(self) -> None:
        """Worker: the basis fits, the analyser's models, analysis + step. Never touches bpy."""
        try:
            for job in self.jobs:
                if self.cancel.is_set():
                    break
                job()
            analyzer = self.analyzer = self.make_analyzer()
            self.report = analyze_for_bake(self.driver, self.source, analyzer, self.cancel, self._progress)
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread
            self.error = exc
        finally:
            self.source.release()

    @property
    def cancelled(self) -> bool:
        return self.cancel.is_set()

    def panel_settings(self):
        """The scene settings the panel reads: the scene the bake started in (the user may switch)."""
        scene = bpy.data.scenes.get(self.scene_name)
        return scene.emotional_avatar if scene is not None else None


def active_bake() -> BakeRun | None:
    return running.running(running.BAKE)


def refuse_if_busy() -> None:
    """No bake while another bake, live mode or set-up writes the avatar's keys (``running``'s rule)."""
    running.refuse(running.BAKE)


def start_bake(context, obj, source, make_analyzer, settings, frame_start: int) -> BakeRun:
    """Read what the worker needs (main thread), start it; returns the run (registered as active)."""
    refuse_if_busy()
    run = BakeRun(obj, context.scene, source, make_analyzer, bake_driver(obj, settings), preparation_jobs(obj),
                  settings, frame_start)
    running.claim(running.BAKE, run)
    run.thread.start()
    context.window_manager.progress_begin(0, run.total)
    publish_progress(run)
    return run


def stop_bake(message: str = "", at_exit: bool = False) -> BakeRun | None:
    """End the active bake: cancel and join its worker, remove the timer, leave ``message`` in the panel.

    ``at_exit``: Blender is quitting, its windows are going and need no event.
    """
    run = take(running.BAKE)
    if run is None:
        return None
    if run.thread.is_alive():
        run.cancel.set()
        run.thread.join(timeout=JOIN_TIMEOUT)
    try:
        bpy.context.window_manager.progress_end()
    except (ReferenceError, AttributeError, RuntimeError):
        pass
    end_modal(run, at_exit)
    try:
        settings = run.panel_settings()
        if settings is not None:
            settings.bake_running = False
            settings.bake_message = message
    except (AttributeError, ReferenceError):   # exit, or the properties are already unregistered
        pass
    return run


class AVATAR_OT_bake_video(SetUpAvatarPoll, ModalJobOperator):
    """Analyze a video and bake the avatar's expression, detail, mirror and head keys for every frame"""

    bl_idname = "avatar.bake_video"
    bl_label = "Bake Video"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: StringProperty(name="Video", subtype='FILE_PATH')
    calibration: StringProperty(name="Calibration", subtype='FILE_PATH',
                                description="Per-user calibration JSON (empty: the person-independent expression network)")
    frame_start: IntProperty(name="Start Frame", default=1)
    gain: FloatProperty(name="Gain", default=1.0, min=0.0, max=3.0)
    mirror_mix: FloatProperty(name="Mirror Mix", default=0.0, min=0.0, max=1.0)
    smoothing: FloatProperty(name="Smoothing", default=0.5, min=0.0, max=0.99)
    head_rotation: BoolProperty(name="Head Rotation", default=True)
    blink: BoolProperty(name="Blink", default=True, description="Bake the eyelids' channels from the video")
    gaze: BoolProperty(name="Gaze", default=True, description="Bake the eyes' gaze channels from the video")
    adapt_neutral: BoolProperty(name="Adapt Neutral", default=False,
                                description="Re-estimate the calibration's neutral slowly from frames it calls "
                                            "neutral (a calibration from another session or light); ignored "
                                            "without a calibration")
    run_modal: BoolProperty(name="Modal", default=False, options={'HIDDEN', 'SKIP_SAVE'},
                            description="Bake in the background of the UI as invoke does (for scripts and "
                                        "tests without a window)")

    kind = running.BAKE
    timer_step = TIMER_STEP

    @classmethod
    def poll(cls, context):
        if active_bake() is not None:
            cls.poll_message_set("A bake is running: wait for it or cancel it")
            return False
        if running.running(running.LIVE) is not None:
            cls.poll_message_set("Live mode is running: stop it before baking")
            return False
        return super().poll(context)

    def _inputs(self):
        """(source, analyzer factory, drive settings); a bad video or calibration fails here, at once."""
        from ..emotional_avatar.expression.persist import load      # scikit-learn: not at add-on load

        if not self.filepath:
            raise InvalidInputError("no video to bake: choose one in the Bake panel or pass filepath")
        classifier = load(bpy.path.abspath(self.calibration)) if self.calibration else None
        crop_shifts, every = landmark_crop_shifts(), network_every()
        adapt = self.adapt_neutral and classifier is not None     # it adapts a calibration's neutral

        def make_analyzer():               # loads the models (and OpenCV): on the worker in the modal path
            from ..emotional_avatar.expression.analyzer import ExpressionAnalyzer

            return ExpressionAnalyzer(classifier=classifier, crop_shifts=crop_shifts, adapt_neutral=adapt,
                                      network_every=every)
        return open_source(bpy.path.abspath(self.filepath)), make_analyzer, drive_settings(self)

    def run(self, context):
        """EXEC: the whole bake here (background and pipeline use); ``run_modal`` takes the modal path."""
        if self.run_modal:
            return self._start_modal(context)
        refuse_if_busy()
        source, make_analyzer, settings = self._inputs()
        wm = context.window_manager
        wm.progress_begin(0, 100)
        try:
            analyzer = make_analyzer()
            report = bake_video(context.active_object, source, analyzer, settings, self.frame_start,
                                progress=lambda done, total: wm.progress_update(int(100 * done / total)))
        finally:
            wm.progress_end()
        self.report({'INFO'}, baked_text(report, analyzer))
        return {'FINISHED'}

    def invoke(self, context, event):
        """Modal bake of ``filepath``; without one, the scene's video, else a file browser asks for it."""
        if not self.filepath:
            self.filepath = context.scene.emotional_avatar.video_path
        if not self.filepath:
            self.run_modal = True                 # execute() after the browser takes the modal path
            context.window_manager.fileselect_add(self)
            return {'RUNNING_MODAL'}
        return self.guarded(self._start_modal, context)

    def _start_modal(self, context):
        source, make_analyzer, settings = self._inputs()
        try:
            run = start_bake(context, context.active_object, source, make_analyzer, settings, self.frame_start)
        except BaseException:
            source.release()
            raise
        return self.start_modal(context, run)

    def stop_job(self):
        stop_bake(CANCELLED)

    def escape(self, context, run):
        stop_bake(CANCELLED)
        self.report({'INFO'}, CANCELLED)
        return {'CANCELLED'}

    def tick(self, context, run):
        if run.thread.is_alive():
            publish_progress(run)
            return {'PASS_THROUGH'}
        return self.guarded(lambda ctx: self._finish(ctx, run), context)

    def _finish(self, context, run: BakeRun):
        """The worker ended: write the keys here, on the main thread, or report why not."""
        stop_bake(f"failed: {run.error}" if run.error is not None else "")
        if run.error is not None:
            raise run.error if isinstance(run.error, Exception) else AvatarError(str(run.error))
        obj = bpy.data.objects.get(run.obj_name)
        if obj is None:
            raise AvatarError(f"'{run.obj_name}' was deleted or renamed during the bake: nothing was written")
        scene = bpy.data.scenes.get(run.scene_name)
        if scene is None:
            raise AvatarError(f"the scene '{run.scene_name}' the bake started in is gone: nothing was written")
        report = write_bake(obj, LiveAvatar(obj, run.settings), run.report, run.frame_start, scene)
        report.seconds = time.perf_counter() - run.started
        text = baked_text(report, run.analyzer)
        settings = run.panel_settings()
        if settings is not None:
            settings.bake_message = text
        self.report({'INFO'}, text)
        return {'FINISHED'}


class AVATAR_OT_bake_cancel(StopJobOperator):
    """Cancel the running bake: nothing is written"""

    bl_idname = "avatar.bake_cancel"
    bl_label = "Cancel Bake"

    kind = running.BAKE

    def run(self, context):
        stop_bake(CANCELLED)
        self.report({'INFO'}, CANCELLED)
        return {'FINISHED'}


@bpy.app.handlers.persistent
def _stop_before_load(*_):
    stop_bake(CANCELLED)


@bpy.app.handlers.persistent
def _clear_after_load(*_):
    """A file saved during a bake says it is baking: no bake survives a load."""
    stop_bake()
    for scene in bpy.data.scenes:
        settings = getattr(scene, "emotional_avatar", None)
        if settings is not None and settings.bake_running:
            settings.bake_running = False


def _stop_at_exit():
    stop_bake(at_exit=True)


classes = (AVATAR_OT_bake_video, AVATAR_OT_bake_cancel)
HANDLERS = (("load_pre", _stop_before_load), ("load_post", _clear_after_load))


def register():
    add_app_handlers(HANDLERS, _stop_at_exit)


def unregister():
    stop_bake(CANCELLED)
    remove_app_handlers(HANDLERS, _stop_at_exit)
