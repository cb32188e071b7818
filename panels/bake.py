"""Bake a video to keyframes: the source video, the frame range start, the controls of live mode.

While a modal bake runs the panel shows its progress and a Cancel button in place of Bake.
"""

import bpy

from ..operators.adapters.scene_settings import copy_drive_fields
from .base import SidebarPanel


def _draw_running(layout, settings):
    """Progress (frames done / total) and Cancel: the video and settings are fixed until it ends."""
    text = f"{settings.bake_frames_done} / {settings.bake_frames_total} frames"
    layout.progress(factor=settings.bake_progress, type='BAR', text=text)
    layout.label(text=settings.bake_message or "baking...", icon='TIME')
    layout.operator("avatar.bake_cancel", icon='CANCEL')


class VIEW3D_PT_emotional_avatar_bake(SidebarPanel, bpy.types.Panel):
    bl_label = "Bake"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.emotional_avatar
        if settings.bake_running:
            _draw_running(layout, settings)
            return
        layout.prop(settings, "video_path", text="Video")
        layout.prop(settings, "bake_frame_start")
        if not settings.video_path:
            layout.label(text="Choose the video to bake", icon='INFO')
        op = layout.operator("avatar.bake_video", icon='KEYINGSET')
        op.filepath = settings.video_path
        op.calibration = settings.calibration_path
        op.frame_start = settings.bake_frame_start
        copy_drive_fields(settings, op)
        op.adapt_neutral = settings.adapt_neutral
        if settings.bake_message:
            layout.label(text=settings.bake_message, icon='INFO')
        else:
            layout.label(text="Esc or Cancel stops a bake; nothing is written until it ends")
