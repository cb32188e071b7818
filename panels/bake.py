"""Bake a video to keyframes: the source video, the frame range start, the controls of live mode."""

import bpy

from .base import SidebarPanel


class VIEW3D_PT_emotional_avatar_bake(SidebarPanel, bpy.types.Panel):
    bl_label = "Bake"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.emotional_avatar
        layout.prop(settings, "video_path", text="Video")
        layout.prop(settings, "bake_frame_start")
        if not settings.video_path:
            layout.label(text="Choose the video to bake", icon='INFO')
        op = layout.operator("avatar.bake_video", icon='KEYINGSET')
        op.filepath = settings.video_path
        op.calibration = settings.calibration_path
        op.frame_start = settings.bake_frame_start
        op.gain, op.mirror_mix = settings.gain, settings.mirror_mix
        op.smoothing, op.head_rotation = settings.smoothing, settings.head_rotation
        layout.label(text="Progress shows in the status bar; Esc is not read during a bake")
