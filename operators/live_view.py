"""Live View: the 3D view framed on the avatar's face, in a shading that shows it; and the viewport's
redraw time, which sets the pace of live mode on a machine without a GPU.

*Live View* frames the active avatar (head, eyes and accessories) from the front in perspective and
picks the shading: Solid with the materials' viewport colours (cheap everywhere), or Material Preview,
which also shows the emotional templates, where a GPU draws (on a CPU renderer it is refused). While live mode
runs, ``RedrawTimer`` measures each redraw of the 3D views, and the Live panel shows it with a warning
when it is too slow for live mode.
"""

from __future__ import annotations

import time
from collections import deque

import bpy
from bpy.props import EnumProperty
from mathutils import Quaternion, Vector

from .base import AvatarOperator, avatar_of

SLOW_REDRAW = 0.1                     # s; above this, live mode shows fewer than ~10 frames a second
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "software")
FRONT = Quaternion((0.7071068, 0.7071068, 0.0, 0.0))     # looking along +Y at the face (-Y side)


def _avatar_parts(head) -> list:
    return [head, *(child for child in head.children if child.type == 'MESH')]


def _world_box(objects) -> tuple[Vector, Vector]:
    corners = [obj.matrix_world @ Vector(corner) for obj in objects for corner in obj.bound_box]
    low = Vector(tuple(min(c[i] for c in corners) for i in range(3)))
    high = Vector(tuple(max(c[i] for c in corners) for i in range(3)))
    return low, high


def frame_avatar(space, head, shading: str) -> None:
    """Point the view ``space`` (a SpaceView3D) at ``head`` from the front and set its shading."""
    low, high = _world_box(_avatar_parts(head))
    view = space.region_3d
    view.view_perspective = 'PERSP'
    view.view_rotation = FRONT
    view.view_location = (low + high) / 2
    size = max(high.z - low.z, high.x - low.x)
    view.view_distance = 1.6 * size * 50.0 / space.lens        # the whole head with a margin, any lens
    space.shading.type = shading
    if shading == 'SOLID':
        space.shading.color_type = 'MATERIAL'                   # irises, brows, beard in their colours
        space.shading.light = 'STUDIO'
    space.overlay.show_floor = space.overlay.show_axis_x = space.overlay.show_axis_y = False


def software_renderer() -> str:
    """The OpenGL renderer's name when it draws on the CPU (no GPU), else "" (also when unknown)."""
    try:
        import gpu

        name = gpu.platform.renderer_get()
    except Exception:  # noqa: BLE001 - no GPU context (background): nothing to tell
        return ""
    return name if any(s in name.lower() for s in SOFTWARE_RENDERERS) else ""


class AVATAR_OT_live_view(AvatarOperator):
    """Frame the avatar's face from the front in this 3D view, in Solid or Material Preview shading"""

    bl_idname = "avatar.live_view"
    bl_label = "Live View"

    shading: EnumProperty(name="Shading", default='SOLID', items=(
        ('SOLID', "Solid", "Viewport colours: irises, brows and beard; cheap to draw"),
        ('MATERIAL', "Material Preview", "Also the emotional templates; slow to draw without a GPU")))

    @classmethod
    def poll(cls, context):
        if context.area is None or context.area.type != 'VIEW_3D':
            cls.poll_message_set("Run it from a 3D view")
            return False
        if avatar_of(context) is None:
            cls.poll_message_set("Select the avatar")
            return False
        return True

    def run(self, context):
        from ..emotional_avatar.errors import AvatarError

        renderer = software_renderer()
        if self.shading == 'MATERIAL' and renderer:
            # measured under Xvfb with llvmpipe: compiling the avatar's shaders froze the window ~2.5 min,
            # then a redraw took seconds
            raise AvatarError(f"Material Preview needs a GPU; this Blender draws on the CPU ({renderer}), where "
                              "it freezes the window for minutes. Use Solid Live View; the templates show in renders")
        frame_avatar(context.space_data, avatar_of(context), self.shading)
        self.report({'INFO'}, f"Live View: {self.shading.title()} shading")
        return {'FINISHED'}


class RedrawTimer:
    """Times every redraw of the 3D views' main regions (scene drawing, overlays included)."""

    def __init__(self):
        self.seconds = deque(maxlen=60)
        self._start = None
        self._handles = [
            bpy.types.SpaceView3D.draw_handler_add(self._begin, (), 'WINDOW', 'PRE_VIEW'),
            bpy.types.SpaceView3D.draw_handler_add(self._end, (), 'WINDOW', 'POST_PIXEL')]

    def _begin(self):
        self._start = time.perf_counter()

    def _end(self):
        if self._start is not None:
            self.seconds.append(time.perf_counter() - self._start)
            self._start = None

    def median(self) -> float:
        """Median redraw time in seconds over the last 60 redraws (0 before the first)."""
        ordered = sorted(self.seconds)
        return ordered[len(ordered) // 2] if ordered else 0.0

    def remove(self) -> None:
        for handle in self._handles:
            try:
                bpy.types.SpaceView3D.draw_handler_remove(handle, 'WINDOW')
            except (ValueError, RuntimeError):
                pass
        self._handles = []


classes = (AVATAR_OT_live_view,)
