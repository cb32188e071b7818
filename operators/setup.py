"""Operators for Avatar Set-up, accessories and handles (Bake Video is in bake.py)."""

from __future__ import annotations

import time

import bpy
from bpy.props import BoolProperty, StringProperty

from . import running
from .base import ActiveMeshPoll, AvatarOperator, SetUpAvatarPoll, avatar_of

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
        from .handles import place_avatar_handles
        from .mouth_cut import cut_closed_mouth, plan_cut

        placement = place_avatar_handles(obj)
        cut = plan_cut(obj, placement)
        if cut is None:
            return placement.vertices, None, None
        return cut.handles, cut, cut_closed_mouth(obj, cut)

    def run(self, context):
        from ..emotional_avatar.animation.defaults import expression_library
        from .rig import compute_setup, write_setup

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
                    from .mouth_cut import restore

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
        from .accessories import ACCESSORY_NAMES, add_default_accessories
        from .rig import write_accessory_keys_for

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


class AVATAR_OT_show_handle_markers(SetUpAvatarPoll, AvatarOperator):
    """Show one marker per handle on the set-up face; move markers, then Re-snap Handles"""

    bl_idname = "avatar.show_handle_markers"
    bl_label = "Show Handle Markers"
    bl_options = {'REGISTER', 'UNDO'}

    def run(self, context):
        from .handle_markers import show_markers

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
        from ..emotional_avatar.animation.defaults import expression_library
        from ..emotional_avatar.handles.placement import snap_unique
        from .handle_markers import marker_positions, remove_markers
        from .meshes import polymesh_from_mesh
        from .rig import compute_setup, read_rig, write_setup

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
