"""The avatar panel (pick the face, set it up, handle status) and its accessories."""

import bpy

from ..operators.adapters.accessories import fit_report, motion_of
from ..operators.adapters.accessory_binding import accessories_of
from ..operators.base import avatar_of
from .base import SidebarPanel
from .status import rig_summary


class VIEW3D_PT_emotional_avatar(SidebarPanel, bpy.types.Panel):
    bl_label = "Emotional Avatar"

    def draw(self, context):
        layout = self.layout
        layout.operator("avatar.add_default_avatar", icon='USER')
        obj = avatar_of(context)
        if obj is not None and ("emotional_avatar" in obj or "emotional_avatar_rig" in obj):
            keys = obj.data.shape_keys
            count = sum(not k.name.startswith("EA ") for k in keys.key_blocks[1:]) if keys else 0   # not ours
            layout.label(text=f"{obj.name}: {len(obj.data.vertices)} vertices, {count} face units")
        elif obj is not None:
            layout.label(text=f"{obj.name}: not an avatar yet", icon='INFO')
        else:
            layout.label(text="No avatar selected", icon='INFO')
        if obj is None:
            return
        summary = rig_summary(obj)
        row = layout.row()
        row.operator("avatar.setup_avatar", icon='MOD_MESHDEFORM',
                     text="Set Up Again" if summary else "Avatar Set-up")
        if summary:
            layout.label(text=summary, icon='CHECKMARK')
            row = layout.row(align=True)
            row.operator("avatar.show_handle_markers", icon='EMPTY_DATA', text="Handle Markers")
            row.operator("avatar.resnap_handles", icon='SNAP_ON', text="Re-snap")
        else:
            layout.label(text="Not set up: handles and expression keys missing", icon='ERROR')


def _avatar_or_hint(layout, context):
    """The selected avatar, or None after drawing the hint to select one."""
    face = avatar_of(context)
    if face is None:
        layout.label(text="Select the avatar", icon='INFO')
    return face


class VIEW3D_PT_emotional_avatar_accessories(SidebarPanel, bpy.types.Panel):
    bl_label = "Accessories"
    bl_parent_id = "VIEW3D_PT_emotional_avatar"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        face = _avatar_or_hint(layout, context)
        if face is None:
            return
        bound = accessories_of(face)
        box = layout.box()
        if not bound:
            box.label(text="No accessories bound")
        for child in bound:
            _draw_accessory(box, child, motion_of(child), fit_report(child))
        layout.operator("avatar.add_default_accessories", icon='ADD')
        layout.operator("avatar.import_makehuman_asset", icon='IMPORT')
        layout.operator("avatar.register_accessory", icon='LINKED', text="Register Selected")
        layout.label(text="Select the accessory, then the face (active)")


def _draw_accessory(layout, obj, motion: str, report: dict | None) -> None:
    """One bound accessory: its name, its binding kind (a toggle), and its last fit's figures."""
    row = layout.row(align=True)
    row.label(text=obj.name, icon='OUTLINER_OB_MESH')
    other = 'deform' if motion == 'rigid' else 'rigid'
    op = row.operator("avatar.set_accessory_motion", text="Rigid" if motion == 'rigid' else "Deform",
                      icon='LOCKED' if motion == 'rigid' else 'MOD_SIMPLEDEFORM', depress=True)
    op.accessory, op.motion = obj.name, other
    if not report or "gap_mean" not in report:
        return
    height = report.get("head_height") or 1.0
    col = layout.column(align=True)
    col.scale_y = 0.8
    col.label(text=f"Gap mean {100 * report['gap_mean'] / height:.2f}%, worst "
                   f"{100 * report['gap_worst'] / height:.2f}% of head height")
    col.label(text=f"Penetration {100 * report['penetration'] / height:.2f}%"
                   + (", placed by .mhclo" if report.get("placement") == "mhclo" else ""))
    if report.get("converged") is False:
        col.label(text="Fit did not converge", icon='ERROR')


class VIEW3D_PT_emotional_avatar_templates(SidebarPanel, bpy.types.Panel):
    bl_label = "Emotional Templates"
    bl_parent_id = "VIEW3D_PT_emotional_avatar"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        face = _avatar_or_hint(layout, context)
        if face is None:
            return
        materials = [m for m in face.data.materials if m is not None and m.node_tree is not None]
        applied = any("EA Templates" in m.node_tree.nodes for m in materials)
        layout.label(text="Face paint mixed in by emotion" if applied else "No templates in the skin",
                     icon='CHECKMARK' if applied else 'INFO')
        row = layout.row(align=True)
        row.operator("avatar.apply_templates", icon='BRUSH_DATA', text="Apply" if not applied else "Replace")
        if applied:
            row.operator("avatar.remove_templates", icon='X', text="Remove")


classes = (VIEW3D_PT_emotional_avatar, VIEW3D_PT_emotional_avatar_accessories, VIEW3D_PT_emotional_avatar_templates)
