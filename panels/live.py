"""Live mode: start/stop, fps and latency, the recognised expression with per-class bars, the controls."""

import bpy

from ..properties import CLASS_NAMES
from .base import SidebarPanel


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
            layout.label(text=f"Expression: {settings.live_label or '...'}", icon='USER')
            col = layout.column(align=True)
            for i, name in enumerate(CLASS_NAMES):
                col.prop(settings, "live_probabilities", index=i, text=name, slider=True)
        else:
            layout.operator("avatar.live", icon='PLAY')
        if settings.live_message:
            layout.label(text=settings.live_message, icon='INFO')
        col = layout.column()
        col.prop(settings, "gain", slider=True)
        col.prop(settings, "mirror_mix", slider=True)
        col.prop(settings, "smoothing", slider=True)
        col.prop(settings, "landmark_filter")
        col.prop(settings, "head_rotation")
