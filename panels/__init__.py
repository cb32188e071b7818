"""Sidebar panels (View3D > Sidebar > Avatar). Panels only draw; operators do the work."""

import bpy


class VIEW3D_PT_emotional_avatar(bpy.types.Panel):
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Avatar"
    bl_label = "Emotional Avatar"

    def draw(self, context):
        layout = self.layout
        layout.operator("avatar.add_default_avatar", icon='USER')
        obj = context.active_object
        if obj is not None and "emotional_avatar" in obj:
            keys = obj.data.shape_keys
            count = len(keys.key_blocks) - 1 if keys else 0
            layout.label(text=f"{obj.name}: {len(obj.data.vertices)} vertices, {count} face units")
        else:
            layout.label(text="No avatar selected", icon='INFO')


classes = (VIEW3D_PT_emotional_avatar,)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
