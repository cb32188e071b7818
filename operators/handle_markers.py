"""Operators: show the set-up face's handles as markers, and snap the moved markers back into handles."""

from __future__ import annotations

from bpy.props import BoolProperty

from ..emotional_avatar.animation.defaults import expression_library
from ..emotional_avatar.handles.placement import snap_unique
from .adapters.handle_markers import marker_positions, remove_markers, show_markers
from .adapters.meshes import polymesh_from_mesh
from .adapters.rig import read_rig
from .adapters.rig_setup import compute_setup, write_setup
from .base import AvatarOperator, SetUpAvatarPoll
from .setup import SETS_PROP


class AVATAR_OT_show_handle_markers(SetUpAvatarPoll, AvatarOperator):
    """Show one marker per handle on the set-up face; move markers, then Re-snap Handles"""

    bl_idname = "avatar.show_handle_markers"
    bl_label = "Show Handle Markers"
    bl_options = {'REGISTER', 'UNDO'}

    def run(self, context):
        markers = show_markers(context.active_object, context.scene)
        self.report({'INFO'}, f"{len(markers)} handle markers: move any, then Re-snap Handles")
        return {'FINISHED'}


class AVATAR_OT_resnap_handles(SetUpAvatarPoll, AvatarOperator):
    """Snap every handle marker to its nearest free vertex and rebuild the basis and expression keys"""

    bl_idname = "avatar.resnap_handles"
    bl_label = "Re-snap Handles"
    bl_options = {'REGISTER', 'UNDO'}

    remove_markers: BoolProperty(name="Remove Markers", default=True)

    def run(self, context):
        face = context.active_object
        old = read_rig(face)
        handles = snap_unique(marker_positions(face), polymesh_from_mesh(face.data).vertices)
        library = expression_library(face.get(SETS_PROP) or None)
        rig, basis, offsets, mesh, notes = compute_setup(face, library, handle_vertices=handles)
        for message in write_setup(face, rig, basis, offsets, mesh):
            self.report({'WARNING'}, message)
        for level, message in notes:
            self.report({level}, message)
        if self.remove_markers:
            remove_markers(face)
        moved = int((old.handle_vertices != rig.handle_vertices).sum()) if old is not None else len(handles)
        self.report({'INFO'}, f"Re-snapped: {moved} handles moved to other vertices")
        return {'FINISHED'}


classes = (AVATAR_OT_show_handle_markers, AVATAR_OT_resnap_handles)
