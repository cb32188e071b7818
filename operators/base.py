"""The one base class every Emotional Avatar operator uses: errors become reports, not crashes."""

from __future__ import annotations

import logging

import bpy

log = logging.getLogger(__name__)


class AvatarOperator(bpy.types.Operator):
    """Runs ``run(context)``; a failure is reported and the operator cancels.

    Blender's undo system restores the scene for ``{'UNDO'}`` operators that cancel, so a
    failed operator leaves the scene as it was. Tests set ``raise_errors = True`` to see tracebacks.
    """

    raise_errors = False

    def run(self, context) -> set[str]:  # pragma: no cover - overridden
        raise NotImplementedError

    def execute(self, context):
        return self.guarded(self.run, context)

    def guarded(self, step, context):
        """``step(context)`` with the failure policy: report, log, cancel (modal steps use it too)."""
        try:
            return step(context)
        except Exception as exc:  # noqa: BLE001 - every failure must become a report
            log.exception("%s failed", self.bl_idname)
            self.report({'ERROR'}, f"{self.bl_label} failed: {exc}")
            if self.raise_errors:
                raise
            return {'CANCELLED'}


def active_mesh(context):
    """The active object if it is a mesh, else None."""
    obj = context.active_object
    return obj if obj is not None and obj.type == 'MESH' else None


class ActiveMeshPoll:
    """Mixin: the operator needs an active mesh."""

    @classmethod
    def poll(cls, context):
        return active_mesh(context) is not None


class SetUpAvatarPoll:
    """Mixin: the operator needs an active mesh that Avatar Set-up has prepared."""

    @classmethod
    def poll(cls, context):
        obj = active_mesh(context)
        return obj is not None and "emotional_avatar_rig" in obj


def avatar_of(context):
    """The avatar head for the active object: itself, or the face an active accessory is bound to."""
    obj = context.active_object
    if obj is not None and obj.parent is not None and "emotional_avatar_binding" in obj:
        return obj.parent
    return obj if obj is not None and obj.type == 'MESH' else None
