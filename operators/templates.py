"""Operators: apply the emotional templates to the avatar's skin material, or take them out again."""

from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty

from ..emotional_avatar.animation import EXPRESSIONS
from ..emotional_avatar.errors import AvatarError
from ..emotional_avatar.templates import builtin_template, load_user_template
from ..emotional_avatar.templates.builtin import BUILTIN_DRAWINGS
from .adapters.template_graph import INPUTS, TEXTURE_SIZE, apply_templates, remove_templates
from .base import ActiveMeshPoll, AvatarOperator


def _template_items(emotion: str):
    items = [('NONE', "None", f"No template for {emotion}")]
    items += [(name.replace(" ", "_").upper(), name.title(), f"Built-in '{name}' (drawn for {made_for})")
              for name, (made_for, _) in BUILTIN_DRAWINGS.items()]
    items.append(('FILE', "Image File", "Your own RGBA image with a JSON of feature points beside it"))
    return items


def _choice(emotion: str, default: str):
    return EnumProperty(name=INPUTS[emotion], items=_template_items(emotion), default=default)


def _image(emotion: str):
    return StringProperty(name=f"{INPUTS[emotion]} Image", subtype='FILE_PATH',
                          description="RGBA image (alpha = paint); feature points in <image>.json")


class AVATAR_OT_apply_templates(ActiveMeshPoll, AvatarOperator):
    """Align an emotional template per emotion to the active avatar's UVs and mix them into its skin"""

    bl_idname = "avatar.apply_templates"
    bl_label = "Apply Templates"
    bl_options = {'REGISTER', 'UNDO'}

    happy: _choice("happy", 'BLUSH')
    happy_image: _image("happy")
    angry: _choice("angry", 'KUMADORI')
    angry_image: _image("angry")
    surprised: _choice("surprised", 'EYE_RINGS')
    surprised_image: _image("surprised")
    sad: _choice("sad", 'TEARS')
    sad_image: _image("sad")
    roughness: BoolProperty(name="Glossy Paint", default=True,
                            description="The paint also lowers the skin's roughness where it covers it")
    size: IntProperty(name="Texture Size", default=TEXTURE_SIZE, min=128, max=4096,
                      description="Pixels along the longer side of the face's UV box")

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def chosen(self) -> dict:
        """emotion -> core Template, from the operator's settings."""
        by_id = {name.replace(" ", "_").upper(): name for name in BUILTIN_DRAWINGS}
        out = {}
        for emotion in EXPRESSIONS:
            choice = getattr(self, emotion)
            if choice == 'FILE':
                path = getattr(self, f"{emotion}_image")
                if not path:
                    raise AvatarError(f"choose an image file for {emotion}")
                out[emotion] = load_user_template(bpy.path.abspath(path))
            elif choice != 'NONE':
                out[emotion] = builtin_template(by_id[choice])
        return out

    def run(self, context):
        chosen = self.chosen()
        wm = context.window_manager
        wm.progress_begin(0, len(chosen) + 1)           # a few seconds: the window's progress indicator
        try:
            report = apply_templates(context.active_object, chosen, self.roughness, self.size,
                                     progress=wm.progress_update)
        finally:
            wm.progress_end()
        parts = [f"{e} {r['points_used']} points" for e, r in report["templates"].items()]
        self.report({'INFO'}, f"Templates in '{report['material']}': {', '.join(parts)} "
                              f"({report['seconds']:.1f} s)")
        return {'FINISHED'}


class AVATAR_OT_remove_templates(ActiveMeshPoll, AvatarOperator):
    """Take the emotional templates out of the active avatar's material, restoring it as it was"""

    bl_idname = "avatar.remove_templates"
    bl_label = "Remove Templates"
    bl_options = {'REGISTER', 'UNDO'}

    def run(self, context):
        count = remove_templates(context.active_object)
        if not count:
            self.report({'INFO'}, "No templates to remove")
            return {'CANCELLED'}
        self.report({'INFO'}, f"Removed the templates from {count} material(s)")
        return {'FINISHED'}


classes = (AVATAR_OT_apply_templates, AVATAR_OT_remove_templates)
