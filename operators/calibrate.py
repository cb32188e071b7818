"""The calibration wizard in Blender: a modal operator polling ``CalibrationWizard`` (worker thread).

Each tick copies the wizard's status (prompt, countdown, frames recorded) into the scene settings for
the panel and the preview image; when training ends the JSON path and the report (accuracy, confusion
matrix, warnings) are stored in the scene settings.
"""

from __future__ import annotations

import json
from pathlib import Path

import bpy

from ..emotional_avatar.errors import AvatarError
from ..emotional_avatar.files import check_output, unique_temp_file
from ..emotional_avatar.live.wizard import CalibrationWizard
from ..properties import CLASS_NAMES, landmark_crop_shifts
from . import running
from .adapters.camera_image import write_preview
from .adapters.scene_settings import source_factory
from .modal import (FAST_TICK, ModalJob, ModalJobOperator, StopJobOperator, add_app_handlers, end_modal,
                    remove_app_handlers, take)

TIMER_STEP = 4 * FAST_TICK            # s; the wizard's status changes a few times a second


class CalibrationRun(ModalJob):
    def __init__(self, wizard):
        super().__init__()
        self.wizard = wizard


def active_calibration() -> CalibrationRun | None:
    return running.running(running.CALIBRATION)


def default_calibration_path() -> Path:
    """Beside the .blend when it is saved, else a fresh file in the user's private temp folder.

    Not one fixed temp name: that was shared by every unsaved file (each overwrote the other's) and
    could be planted by another user as a symlink the write followed.
    """
    if bpy.data.filepath:
        blend = Path(bpy.data.filepath)
        return blend.with_name(blend.stem + "_calibration.json")
    return unique_temp_file("calibration-", ".json")


def start_calibration(context) -> CalibrationRun:
    running.refuse(running.CALIBRATION)   # live mode has the webcam, or a calibration runs already
    settings = context.scene.emotional_avatar
    labels = [name for name, on in zip(CLASS_NAMES, settings.calibration_classes) if on]
    out = Path(bpy.path.abspath(settings.calibration_path)) if settings.calibration_path else default_calibration_path()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)     # as the wizard did, but before the recording
    except OSError as exc:
        raise AvatarError(f"cannot make the folder for the calibration file {out}: {exc.strerror}") from None
    check_output(out, what="calibration file")          # a bad path fails now, not after the recording
    # every frame of a video (unpaced), in order: the countdown runs in the video's own time
    wizard = CalibrationWizard(source_factory(settings, paced=False), out, labels,
                               settings.calibration_frames, settings.calibration_countdown,
                               crop_shifts=landmark_crop_shifts(), appearance=settings.calibration_network,
                               takes=min(settings.calibration_takes, settings.calibration_frames))
    run = CalibrationRun(wizard)
    running.claim(running.CALIBRATION, run)
    wizard.start()
    settings.calibration_running = True
    settings.calibration_stage = "starting"
    settings.calibration_accuracy = -1.0
    settings.calibration_report = ""
    return run


def report_dict(report) -> dict:
    """The report as the panel stores it (JSON in a string property)."""
    return {"classes": list(report.classes), "accuracy": report.accuracy,
            "balanced_accuracy": report.balanced_accuracy, "across": report.across, "folds": report.folds,
            "recall": report.recall, "confusion": report.confusion.tolist(), "warnings": list(report.warnings),
            "weak": list(report.weak), "alike": [list(pair) for pair in report.alike]}


def calibration_tick(run: CalibrationRun, scene) -> str:
    """Copy the wizard's status to the scene; returns the stage (countdown, recording, training, done, ...)."""
    settings = scene.emotional_avatar
    wizard = run.wizard
    status = wizard.status
    settings.calibration_stage = status.stage
    settings.calibration_prompt = status.prompt
    settings.calibration_countdown_left = status.countdown
    settings.calibration_recorded = status.recorded
    preview = wizard.latest_preview()
    if preview is not None:
        write_preview(*preview)
    if status.stage == "done" and not wizard.alive:
        settings.calibration_path = str(wizard.out_path)
        settings.calibration_accuracy = wizard.report.balanced_accuracy
        settings.calibration_report = json.dumps(report_dict(wizard.report))
    elif status.stage in ("failed", "stopped"):
        failed = {"error": status.message}
        if status.stage == "failed" and wizard.report is not None:      # refused: show what was measured
            failed.update(report_dict(wizard.report))
        settings.calibration_report = json.dumps(failed)
    return status.stage


def stop_calibration() -> CalibrationRun | None:
    run = take(running.CALIBRATION)
    if run is None:
        return None
    run.wizard.stop()
    end_modal(run)
    try:
        bpy.context.scene.emotional_avatar.calibration_running = False
    except AttributeError:
        pass
    return run


class AVATAR_OT_calibrate(ModalJobOperator):
    """Record each expression from the capture source (with a countdown), then train your own classifier"""

    bl_idname = "avatar.calibrate"
    bl_label = "Calibrate"

    kind = running.CALIBRATION
    timer_step = TIMER_STEP

    @classmethod
    def poll(cls, context):
        if active_calibration() is not None:
            cls.poll_message_set("A calibration is running")
            return False
        return True

    def run(self, context):
        return self.start_modal(context, start_calibration(context))

    def stop_job(self):
        stop_calibration()

    def escape(self, context, run):
        stop_calibration()
        calibration_tick(run, context.scene)
        self.report({'INFO'}, "Calibration stopped")
        return {'CANCELLED'}

    def tick(self, context, run):
        stage = calibration_tick(run, context.scene)
        # every tick, the last one included: the panel must show the report (or the error) the moment the
        # run ends, not when the pointer next moves over it
        for area in context.screen.areas if context.screen else ():
            area.tag_redraw()
        if stage == "done" and not run.wizard.alive:
            stop_calibration()
            report = run.wizard.report
            for warning in report.warnings:
                self.report({'WARNING'}, warning)
            self.report({'INFO'}, f"Calibration saved to {run.wizard.out_path} (balanced accuracy "
                                  f"{report.balanced_accuracy:.0%} on held-out {report.across})")
            return {'FINISHED'}
        if stage == "failed":
            stop_calibration()
            self.report({'ERROR'}, f"Calibration failed: {run.wizard.status.message}")
            return {'CANCELLED'}
        return {'PASS_THROUGH'}


class AVATAR_OT_calibrate_stop(StopJobOperator):
    """Stop the calibration and release the camera"""

    bl_idname = "avatar.calibrate_stop"
    bl_label = "Stop Calibration"

    kind = running.CALIBRATION

    def run(self, context):
        run = stop_calibration()
        calibration_tick(run, context.scene)
        self.report({'INFO'}, "Calibration stopped")
        return {'FINISHED'}


@bpy.app.handlers.persistent
def _stop_on_load(*_):
    stop_calibration()


classes = (AVATAR_OT_calibrate, AVATAR_OT_calibrate_stop)


HANDLERS = (("load_pre", _stop_on_load),)


def register():
    add_app_handlers(HANDLERS)


def unregister():
    stop_calibration()
    remove_app_handlers(HANDLERS)

