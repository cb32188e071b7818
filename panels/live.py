"""Live mode: start/stop, fps and latency, the recognised expression with per-class bars, how many frames
have adapted the neutral (with "Adapt Neutral"), the controls."""

import bpy

from ..operators.live_view import SLOW_REDRAW, software_renderer
from ..properties import CLASS_NAMES
from .base import SidebarPanel


def _draw_redraw_cost(layout, settings) -> None:
    """The viewport's redraw time, and what to do when it holds live mode back (no GPU, say)."""
    if settings.live_redraw_ms <= 0:
        return
    if settings.live_redraw_ms < 1000 * SLOW_REDRAW:
        layout.label(text=f"Viewport redraw {settings.live_redraw_ms:.0f} ms")
        return
    col = layout.column(align=True)
    col.label(text=f"Viewport redraw {settings.live_redraw_ms:.0f} ms: slow here", icon='ERROR')
    col.label(text="Hide the 3D view for more frames")


class VIEW3D_PT_emotional_avatar_live(SidebarPanel, bpy.types.Panel):
    bl_label = "Live"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.emotional_avatar
        if settings.live_running:
            layout.operator("avatar.live_stop", icon='PAUSE', depress=True)
            row = layout.row()
            row.label(text=f"{settings.live_fps:.0f} fps")
            row.label(text=f"{settings.live_latency_ms:.0f} ms latency")
            _draw_redraw_cost(layout, settings)
            layout.label(text=f"Expression: {settings.live_label or '...'}", icon='USER')
            if settings.live_neutral_adapted >= 0:
                layout.label(text=f"Neutral adapted on {settings.live_neutral_adapted} frames", icon='MOD_SMOOTH')
            col = layout.column(align=True)
            for i, name in enumerate(CLASS_NAMES):
                col.prop(settings, "live_probabilities", index=i, text=name, slider=True)
        else:
            layout.operator("avatar.live", icon='PLAY')
        row = layout.row(align=True)
        row.operator("avatar.live_view", text="Live View", icon='VIEW_CAMERA').shading = 'SOLID'
        with_templates = row.row(align=True)
        with_templates.enabled = not software_renderer()      # Material Preview needs a GPU
        with_templates.operator("avatar.live_view", text="With Templates", icon='MATERIAL').shading = 'MATERIAL'
        if settings.live_message:
            layout.label(text=settings.live_message, icon='INFO')
        col = layout.column()
        col.prop(settings, "gain", slider=True)
        col.prop(settings, "mirror_mix", slider=True)
        col.prop(settings, "smoothing", slider=True)
        col.prop(settings, "landmark_filter")
        col.prop(settings, "head_rotation")
        eyes = col.row(align=True)
        eyes.prop(settings, "blink", toggle=True)
        eyes.prop(settings, "gaze", toggle=True)
        adapt = col.row()
        # meaningful with a calibration only, and read when live mode or a bake starts
        adapt.enabled = bool(settings.calibration_path) and not settings.live_running
        adapt.prop(settings, "adapt_neutral")
