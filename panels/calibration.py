"""The calibration wizard: classes to record, the prompt and countdown, the result with its confusion matrix."""

import bpy

from ..properties import CLASS_NAMES
from .base import SidebarPanel
from .status import calibration_report


class VIEW3D_PT_emotional_avatar_calibration(SidebarPanel, bpy.types.Panel):
    bl_label = "Calibration"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.emotional_avatar
        if settings.calibration_running:
            box = layout.box()
            box.label(text=settings.calibration_prompt or "Starting the camera...", icon='REC')
            if settings.calibration_stage == "countdown":
                box.label(text=f"Recording in {settings.calibration_countdown_left:.0f} s")
            elif settings.calibration_stage == "recording":
                box.label(text=f"Recorded {settings.calibration_recorded} / {settings.calibration_frames} frames "
                               f"in {settings.calibration_takes} takes")
            elif settings.calibration_stage == "training":
                box.label(text="Training on the recorded frames...")
            layout.operator("avatar.calibrate_stop", icon='CANCEL')
            return
        row = layout.row(align=True)
        for i, name in enumerate(CLASS_NAMES):
            row.prop(settings, "calibration_classes", index=i, text=name[:3].title(), toggle=True)
        layout.prop(settings, "calibration_frames")
        layout.prop(settings, "calibration_takes")
        layout.prop(settings, "calibration_countdown")
        layout.prop(settings, "calibration_network")
        layout.prop(settings, "calibration_path")
        layout.operator("avatar.calibrate", icon='REC', text="Calibrate" if not settings.calibration_path
                        else "Calibrate Again")
        layout.label(text="Calibrate in the light you will play in", icon='LIGHT')
        report = calibration_report(settings)
        if report is None:
            if not settings.calibration_path:
                layout.label(text="Uncalibrated: person-independent expression network", icon='INFO')
            return
        if "error" in report:
            alert = layout.column()
            alert.alert = True
            alert.label(text=report["error"], icon='ERROR')
            if "confusion" not in report:
                return
        draw_report(layout.box(), report)


def draw_report(box, report):
    """Balanced accuracy on held-out takes, the confusion matrix (rows: true class with its recall) and, in
    red, the classes below 0.6 recall, the pairs that look alike and the other warnings."""
    score = report.get("balanced_accuracy", report["accuracy"])
    across = report.get("across", "folds")
    box.label(text=f"Balanced accuracy {score:.0%} on held-out {across}",
              icon='CHECKMARK' if score >= 0.95 else 'INFO')
    classes = report["classes"]
    weak = set(report.get("weak", ()))
    grid = box.column(align=True)
    header = grid.row(align=True)
    header.label(text="true \\ found")
    for c in classes:
        header.label(text=c[:4])
    for c, counts in zip(classes, report["confusion"]):
        row = grid.row(align=True)
        row.alert = c in weak                    # red: this class is not recognised reliably
        row.label(text=f"{c} {report['recall'][c]:.0%}")
        for v in counts:
            row.label(text=str(v))
    warnings = box.column()
    warnings.alert = True
    for warning in report["warnings"]:
        warnings.label(text=warning, icon='ERROR')
