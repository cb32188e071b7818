"""The capture source: a webcam by index or a video file."""

import bpy

from .base import SidebarPanel


class VIEW3D_PT_emotional_avatar_source(SidebarPanel, bpy.types.Panel):
    bl_label = "Capture Source"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.emotional_avatar
        layout.prop(settings, "source_kind", expand=True)
        if settings.source_kind == 'CAMERA':
            layout.prop(settings, "camera_index")
        else:
            layout.prop(settings, "video_path")
            layout.prop(settings, "loop_video")
            if not settings.video_path:
                layout.label(text="Choose a video file", icon='ERROR')
        layout.prop(settings, "show_preview")
        if settings.show_preview:
            layout.label(text="Image Editor: 'EA Camera Preview'", icon='IMAGE_DATA')
