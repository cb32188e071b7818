"""Accessory operators: Add Default Accessories, Register Selected, Import MakeHuman Asset, and the binding kind
(deform or rigid)."""

from __future__ import annotations

import time

import bpy
from bpy.props import BoolProperty, EnumProperty, StringProperty

from .adapters.accessories import (ACCESSORY_NAMES, add_default_accessories, import_makehuman_asset, rebind,
                                   register_existing)
from .adapters.rig_setup import write_accessory_keys_for
from .base import ActiveMeshPoll, AvatarOperator, avatar_of

MOTION_ITEMS = (
    ('auto', "Automatic", "Rigid for glasses, hats, earrings and meshes that barely touch the skin; "
                          "deforming for hair, brows and beards"),
    ('deform', "Deform", "Bend with the face: its contact layer stays on the skin (hair, brows, beards)"),
    ('rigid', "Rigid", "Follow the face without bending, in the frame of its contact points (glasses, hats)"))


def _report_fit(operator, name: str, report: dict) -> None:
    """The fit's figures in the status bar: contact-layer gap, penetration, convergence."""
    height = report.get("head_height") or 1.0
    operator.report({'INFO'}, f"Registered '{name}' ({report.get('motion', 'deform')}, {report['ld_points']} "
                              f"contact points): gap mean {100 * report['gap_mean'] / height:.2f}% worst "
                              f"{100 * report['gap_worst'] / height:.2f}%, penetration "
                              f"{100 * report['penetration'] / height:.2f}% of the head's height")
    if report.get("converged") is False:
        operator.report({'WARNING'}, f"'{name}': the fit did not converge (accepted)")


def _write_keys(face: bpy.types.Object) -> None:
    if face.data.shape_keys is not None:
        write_accessory_keys_for(face)


class AVATAR_OT_add_default_accessories(ActiveMeshPoll, AvatarOperator):
    """Make accessories for the active face and bind them to it: topknot and eyebrows, and on request a
    beard and moustache (off by default: they hide the mouth's expressions)"""

    bl_idname = "avatar.add_default_accessories"
    bl_label = "Add Default Accessories"
    bl_options = {'REGISTER', 'UNDO'}

    beard: BoolProperty(name="Beard", default=False, description="A full beard (hides the mouth's expressions)")
    moustache: BoolProperty(name="Moustache", default=False, description="A moustache over the upper lip")
    topknot: BoolProperty(name="Topknot", default=True)
    eyebrows: BoolProperty(name="Eyebrows", default=True)

    def run(self, context):
        face = avatar_of(context)
        names = [n for n in ACCESSORY_NAMES if getattr(self, n)]
        wm = context.window_manager
        wm.progress_begin(0, 2 * len(names))        # register each, then write each one's keys
        try:
            t0 = time.perf_counter()
            made = add_default_accessories(face, names, progress=wm.progress_update)
            if face.data.shape_keys is not None:
                write_accessory_keys_for(face, progress=lambda done: wm.progress_update(len(names) + done))
        finally:
            wm.progress_end()
        self.report({'INFO'}, f"Added {', '.join(o.name for o in made)} ({time.perf_counter() - t0:.1f} s)")
        return {'FINISHED'}


class AVATAR_OT_register_accessory(AvatarOperator):
    """Fit the selected accessory mesh onto the active face from where it is placed, and bind it"""

    bl_idname = "avatar.register_accessory"
    bl_label = "Register Accessory"
    bl_options = {'REGISTER', 'UNDO'}

    rule: EnumProperty(name="Binding", items=(
        ('triangle', "Closest Point", "Bind each LD point to the closest point on a face triangle (more accurate)"),
        ('vertex', "Nearest Vertex", "Bind each LD point to its nearest face vertex (the paper's rule)")))
    motion: EnumProperty(name="Motion", items=MOTION_ITEMS, default='auto')
    accept_unconverged: BoolProperty(name="Accept Unconverged", default=False,
                                     description="Apply the fit even when it did not converge")

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and len(context.selected_objects) == 2

    def run(self, context):
        face = context.active_object
        accessory = next(o for o in context.selected_objects if o is not face)
        report = register_existing(face, accessory, self.rule, self.motion, self.accept_unconverged)
        _write_keys(face)
        _report_fit(self, accessory.name, report)
        return {'FINISHED'}


class AVATAR_OT_import_makehuman_asset(ActiveMeshPoll, AvatarOperator):
    """Add a MakeHuman asset (.mhclo with its .obj) to the avatar: exact on MakeHuman topology, registered elsewhere"""

    bl_idname = "avatar.import_makehuman_asset"
    bl_label = "Import MakeHuman Asset"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: StringProperty(name="File", subtype='FILE_PATH', description="The asset's .mhclo (or its .obj)")
    filter_glob: StringProperty(default="*.mhclo;*.obj", options={'HIDDEN'})
    motion: EnumProperty(name="Motion", items=MOTION_ITEMS, default='auto')
    accept_unconverged: BoolProperty(name="Accept Unconverged", default=False,
                                     description="Add the asset even when its registration did not converge")

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def run(self, context):
        if not self.filepath:
            self.report({'ERROR'}, "Pick the asset's .mhclo file")
            return {'CANCELLED'}
        face = avatar_of(context)
        obj, report = import_makehuman_asset(face, bpy.path.abspath(self.filepath), self.motion,
                                             self.accept_unconverged)
        _write_keys(face)
        how = "by its .mhclo" if report["placement"] == "mhclo" else "by registration (not MakeHuman topology)"
        self.report({'INFO'}, f"Added '{obj.name}' {how}")
        if report["placement"] != "mhclo":
            _report_fit(self, obj.name, report)
        return {'FINISHED'}


class AVATAR_OT_set_accessory_motion(AvatarOperator):
    """Bind the accessory again as deforming or rigid, where it is now"""

    bl_idname = "avatar.set_accessory_motion"
    bl_label = "Set Accessory Motion"
    bl_options = {'REGISTER', 'UNDO', 'INTERNAL'}

    accessory: StringProperty(name="Accessory")
    motion: EnumProperty(name="Motion", items=MOTION_ITEMS[1:], default='rigid')

    def run(self, context):
        face = avatar_of(context)
        obj = bpy.data.objects.get(self.accessory)
        if face is None or obj is None or obj.parent is not face:
            self.report({'ERROR'}, f"'{self.accessory}' is not an accessory of the selected avatar")
            return {'CANCELLED'}
        rebind(face, obj, self.motion)
        _write_keys(face)
        self.report({'INFO'}, f"'{obj.name}' now {'moves rigidly' if self.motion == 'rigid' else 'deforms'}")
        return {'FINISHED'}


classes = (AVATAR_OT_add_default_accessories, AVATAR_OT_register_accessory, AVATAR_OT_import_makehuman_asset,
           AVATAR_OT_set_accessory_motion)
