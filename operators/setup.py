"""Avatar Set-up: the operator that rigs the active face (handles, basis, expression keys)."""

from __future__ import annotations

import bpy
from bpy.props import BoolProperty, StringProperty

from ..emotional_avatar.animation.defaults import expression_library
from . import running
from .adapters.handles import place_avatar_handles
from .adapters.mouth_cut import cut_closed_mouth, plan_cut, restore
from .adapters.rig_setup import compute_setup, write_setup
from .base import ActiveMeshPoll, AvatarOperator

SETS_PROP = "emotional_avatar_sets"     # the displacement-set file the face was set up with ("" = defaults)


class AVATAR_OT_setup_avatar(ActiveMeshPoll, AvatarOperator):
    """Find the face (render, detect, ray-cast), place 100 handles, build the deformation basis
    and the expression shape keys on the active mesh"""

    bl_idname = "avatar.setup_avatar"
    bl_label = "Avatar Set-up"
    bl_options = {'REGISTER', 'UNDO'}

    displacement_sets: StringProperty(
        name="Displacement Sets", subtype='FILE_PATH',
        description="Expressions recorded with 'python -m emotional_avatar record' (JSON); "
                    "empty: the defaults that ship with the extension")
    open_closed_mouth: BoolProperty(
        name="Open a Closed Mouth", default=True,
        description="Where the lips are one surface (a scan, a remeshed head), cut them apart along their "
                    "line and add a dark mouth bag behind them, so the mouth can open cleanly")

    def _open_mouth(self, obj):
        """(handle vertices or None, the cut or None, the snapshot to restore or None): with the option on,
        the handles are placed here and a closed mouth is cut open before the basis is fitted."""
        if not self.open_closed_mouth or obj is None or obj.type != 'MESH':
            return None, None, None
        placement = place_avatar_handles(obj)
        cut = plan_cut(obj, placement)
        if cut is None:
            return placement.vertices, None, None
        return cut.handles, cut, cut_closed_mouth(obj, cut)

    def run(self, context):
        obj = context.active_object
        wm = context.window_manager
        running.refuse(running.SETUP)           # live mode or a bake is writing these keys
        wm.progress_begin(0, 3)
        try:
            sets_path = bpy.path.abspath(self.displacement_sets) if self.displacement_sets else ""
            library = expression_library(sets_path or None)
            wm.progress_update(1)
            handles, cut, snapshot = self._open_mouth(obj)
            try:
                rig, basis, offsets, mesh, notes = compute_setup(obj, library, handle_vertices=handles)
                wm.progress_update(2)
                renamed = write_setup(obj, rig, basis, offsets, mesh)
            except Exception:
                if snapshot is not None:            # the mesh as it was, uncut
                    restore(obj, *snapshot)
                raise
            if snapshot is not None:
                snapshot[0].free()
            obj[SETS_PROP] = sets_path
        finally:
            wm.progress_end()
        for message in (*renamed, *library.problems):
            self.report({'WARNING'}, message)
        for level, message in notes:
            self.report({level}, message)
        if cut is not None:
            self.report({'INFO'}, f"The mouth was closed: its lips were cut apart along {len(cut.line) - 1} edges "
                                  f"and a mouth bag added behind them ({cut.added} vertices added)")
        self.report({'INFO'}, f"Set up '{obj.name}': {len(rig.handle_vertices)} handles, "
                              f"{len(rig.fixed_vertices)} fixed vertices, {len(offsets)} expression keys")
        return {'FINISHED'}


classes = (AVATAR_OT_setup_avatar,)
