"""Close-up renders of a set-up head's mouth at rest and at each EA key, to look at.

Workbench (studio light), orthographic, square, framed on the mouth in the face's own frame (so a
centimetre Y-up head is framed as the default one). One PNG per key, and a sheet of them all. The skin is
one colour; a material the head carries shows in its viewport colour (the dark mouth bag Avatar Set-up
adds to a closed mouth), so what an opened mouth shows is seen as a user sees it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import bpy
from mathutils import Matrix, Vector

from .measure import EXPRESSION_KEYS, HeadSetup

CLOSEUP_PX = 384
#: the close-up shows this many mouth widths across
FRAME_WIDTHS = 1.8


#: what a close-up frames: (landmarks at its centre, None for the face frame's origin at the mouth; the two
#: landmarks whose distance sets its width; how many of those widths it shows): the mouth, or both eyes
#: with their brows
REGIONS = {"mouth": (None, (61, 291), FRAME_WIDTHS), "eyes": ((33, 133, 263, 362), (33, 263), 1.5)}


def _camera(head: HeadSetup, scene: bpy.types.Scene, region: str = "mouth") -> bpy.types.Object:
    """An orthographic camera in front of ``region``, looking back along the face's forward axis."""
    middle, (a, b), widths = REGIONS[region]
    world = head.obj.matrix_world
    to_world = world.to_3x3()
    centre = world @ Vector(head.frame.origin if middle is None else
                            np.mean([head.rest[head.handle_of[k]] for k in middle], axis=0))
    forward = (to_world @ Vector(head.frame.forward)).normalized()
    up = (to_world @ Vector(head.frame.up)).normalized()
    right = up.cross(forward)
    width = (to_world @ Vector(head.rest[head.handle_of[a]] - head.rest[head.handle_of[b]])).length
    data = bpy.data.cameras.new("EA close-up")
    data.type, data.ortho_scale = 'ORTHO', widths * width
    data.clip_start, data.clip_end = 0.001, 10.0
    cam = bpy.data.objects.new("EA close-up", data)
    rotation = Matrix((right, up, forward)).transposed().to_4x4()      # camera looks down its -Z
    cam.matrix_world = Matrix.Translation(centre + forward * (4 * width)) @ rotation
    scene.collection.objects.link(cam)
    return cam


SKIN = (0.8, 0.6, 0.5)


def _configure(scene: bpy.types.Scene) -> None:
    scene.render.engine = 'BLENDER_WORKBENCH'
    scene.display.shading.light = 'STUDIO'
    scene.display.shading.color_type = 'MATERIAL'
    scene.display.shading.single_color = SKIN
    scene.display.shading.show_cavity = False
    scene.render.resolution_x = scene.render.resolution_y = CLOSEUP_PX
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'PNG'


def _show_only(obj: bpy.types.Object, name: str | None) -> None:
    for key in obj.data.shape_keys.key_blocks[1:]:
        key.value = 1.0 if key.name == name else 0.0


def _skin_in_empty_slots(obj: bpy.types.Object) -> list[int]:
    """Fill ``obj``'s empty material slots (or give it one) with a skin-coloured material; returns the
    slots filled (-1: the slot was added) for ``_empty_again``."""
    mat = bpy.data.materials.get("EA close-up skin") or bpy.data.materials.new("EA close-up skin")
    mat.diffuse_color = (*SKIN, 1.0)
    mats = obj.data.materials
    if len(mats) == 0:
        mats.append(mat)
        return [-1]
    filled = [k for k, m in enumerate(mats) if m is None]
    for k in filled:
        mats[k] = mat
    return filled


def _empty_again(obj: bpy.types.Object, filled: list[int]) -> None:
    mats = obj.data.materials
    if filled == [-1]:
        mats.pop()
        return
    for k in filled:
        mats[k] = None


def render_closeups(head: HeadSetup, folder: Path, region: str = "mouth") -> list[Path]:
    """Render ``region`` (the mouth, or "eyes" with the brows) at rest and at each expression key at 1.0
    into ``folder``; returns the PNGs (the last one is the sheet, all of them side by side, labelled in the
    file names' order: ``sheet.png`` for the mouth, ``sheet_eyes.png``)."""
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    scene = bpy.context.scene
    _configure(scene)
    scene.camera = _camera(head, scene, region)
    prefix = "" if region == "mouth" else f"{region}_"
    paths = []
    filled = _skin_in_empty_slots(head.obj)
    try:
        for name in (None, *EXPRESSION_KEYS):
            _show_only(head.obj, name)
            path = folder / f"{prefix}{len(paths)}_{(name or 'rest').removeprefix('EA ').replace(' ', '_')}.png"
            scene.render.filepath = str(path)
            bpy.ops.render.render(write_still=True)
            paths.append(path)
    finally:
        _empty_again(head.obj, filled)
        _show_only(head.obj, None)
        cam = scene.camera
        scene.camera = None
        data = cam.data
        bpy.data.objects.remove(cam)
        bpy.data.cameras.remove(data)
    sheet = folder / f"sheet{'_' + region if prefix else ''}.png"
    cv2.imwrite(str(sheet), np.hstack([cv2.imread(str(p)) for p in paths]))
    return [*paths, sheet]
