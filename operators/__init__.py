"""Blender operators: read Blender data, call the core, write results back, report errors.

Heavy work (and the core's scipy/OpenCV imports) happens inside ``execute``; registering stays light.
"""

import bpy

from .base import AvatarOperator


class AVATAR_OT_add_default_avatar(AvatarOperator):
    """Add the bundled MakeHuman head (CC0) with eyes and ARKit face-unit shape keys"""

    bl_idname = "avatar.add_default_avatar"
    bl_label = "Add Default Avatar"
    bl_options = {'REGISTER', 'UNDO'}

    def run(self, context):
        from .avatar import add_default_avatar

        head = add_default_avatar(context.collection)
        for obj in context.selected_objects:
            obj.select_set(False)
        head.select_set(True)
        context.view_layer.objects.active = head
        units = sum(not k.name.startswith("EA ") for k in head.data.shape_keys.key_blocks[1:])   # the blinks are ours
        self.report({'INFO'}, f"Added {head.name} ({len(head.data.vertices)} vertices, {units} face units)")
        return {'FINISHED'}


from .setup import (AVATAR_OT_add_default_accessories,  # noqa: E402
                    AVATAR_OT_resnap_handles, AVATAR_OT_setup_avatar, AVATAR_OT_show_handle_markers)
from .accessory_ops import (AVATAR_OT_import_makehuman_asset, AVATAR_OT_register_accessory,  # noqa: E402
                            AVATAR_OT_set_accessory_motion)

from . import bake, caches, calibrate, live, live_view  # noqa: E402

classes = (AVATAR_OT_add_default_avatar, AVATAR_OT_add_default_accessories, AVATAR_OT_register_accessory,
           AVATAR_OT_setup_avatar, AVATAR_OT_show_handle_markers, AVATAR_OT_resnap_handles,
           AVATAR_OT_import_makehuman_asset, AVATAR_OT_set_accessory_motion,
           *bake.classes, *live.classes, *live_view.classes, *calibrate.classes)

from .templates import classes as template_classes  # noqa: E402

classes += template_classes
MODULES = (caches, live, calibrate, bake)    # their register()/unregister() add and remove handlers


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    for module in MODULES:
        module.register()


def unregister():
    for module in reversed(MODULES):
        module.unregister()              # stops a running session or bake first: threads, timer, camera
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
