"""Sidebar panels (View3D > Sidebar > Avatar). Panels only draw; operators do the work.

Order in the sidebar: the avatar (and its accessories), the capture source, calibration, live, bake.
"""

import bpy

from . import avatar, bake, calibration, capture, live

classes = (*avatar.classes, capture.VIEW3D_PT_emotional_avatar_source,
           calibration.VIEW3D_PT_emotional_avatar_calibration, live.VIEW3D_PT_emotional_avatar_live,
           bake.VIEW3D_PT_emotional_avatar_bake)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
