"""Add Default Avatar: the bundled MakeHuman head, with its eyes and face-unit shape keys."""

from __future__ import annotations

from .adapters.avatar import add_default_avatar
from .base import AvatarOperator


class AVATAR_OT_add_default_avatar(AvatarOperator):
    """Add the bundled MakeHuman head (CC0) with eyes and ARKit face-unit shape keys"""

    bl_idname = "avatar.add_default_avatar"
    bl_label = "Add Default Avatar"
    bl_options = {'REGISTER', 'UNDO'}

    def run(self, context):
        head = add_default_avatar(context.collection)
        for obj in context.selected_objects:
            obj.select_set(False)
        head.select_set(True)
        context.view_layer.objects.active = head
        units = sum(not k.name.startswith("EA ") for k in head.data.shape_keys.key_blocks[1:])   # the blinks are ours
        self.report({'INFO'}, f"Added {head.name} ({len(head.data.vertices)} vertices, {units} face units)")
        return {'FINISHED'}


classes = (AVATAR_OT_add_default_avatar,)
