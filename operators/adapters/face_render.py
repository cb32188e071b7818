"""Headless renders of an avatar's face for the landmark detector, in a throw-away scene.

The user's scene is never touched: a temporary scene holds a temporary copy of the mesh's rest
shape (no shape keys, no modifiers), a camera and a light, and everything is removed afterwards.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
import bpy
from mathutils import Matrix, Vector

from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.handles import PinholeCamera
from .meshes import mesh_from_polymesh, polymesh_from_mesh

RENDER_SIZE = 640
FOCAL_MM = 50.0
SENSOR_MM = 36.0


def _camera_pose(target: Vector, height: float) -> Matrix:
    """A camera on -Y of ``target`` (Blender's front view) that frames ``height`` metres vertically."""
    distance = 1.1 * height * FOCAL_MM / SENSOR_MM
    rotation = Matrix.Rotation(np.pi / 2, 4, 'X')            # look along +Y, Z up
    return Matrix.Translation(target - Vector((0.0, distance, 0.0))) @ rotation


def render_rest_shape(obj: bpy.types.Object, target: Vector, height: float,
                      size: int = RENDER_SIZE) -> tuple[np.ndarray, PinholeCamera]:
    """Render ``obj``'s rest shape with a camera framing ``target``; returns (RGB uint8, camera in obj's frame)."""
    import cv2

    scene = bpy.data.scenes.new("EA face render")
    created = []
    try:
        proxy_mesh = mesh_from_polymesh("EA face render", polymesh_from_mesh(obj.data))
        proxy = bpy.data.objects.new("EA face render", proxy_mesh)
        proxy.matrix_world = obj.matrix_world
        scene.collection.objects.link(proxy)
        cam_data = bpy.data.cameras.new("EA face render")
        cam_data.lens, cam_data.sensor_width, cam_data.sensor_fit = FOCAL_MM, SENSOR_MM, 'HORIZONTAL'
        camera = bpy.data.objects.new("EA face render camera", cam_data)
        camera.matrix_world = _camera_pose(target, height)
        scene.collection.objects.link(camera)
        created += [proxy, camera, proxy_mesh, cam_data]
        scene.camera = camera
        scene.render.engine = 'BLENDER_WORKBENCH'
        scene.display.shading.light = 'STUDIO'
        scene.display.shading.color_type = 'SINGLE'
        scene.display.shading.single_color = (0.8, 0.6, 0.5)
        scene.render.resolution_x = scene.render.resolution_y = size
        scene.render.resolution_percentage = 100
        scene.render.image_settings.file_format = 'PNG'
        path = os.path.join(tempfile.mkdtemp(prefix="ea_face_"), "face.png")
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True, scene=scene.name)
        bgr = cv2.imread(path)
        os.remove(path)
        os.rmdir(os.path.dirname(path))
        if bgr is None:
            raise AvatarError("the face render could not be read back")
        focal_px = FOCAL_MM / SENSOR_MM * size
        to_local = np.array(obj.matrix_world.inverted() @ camera.matrix_world)
        return bgr[:, :, ::-1].copy(), PinholeCamera(to_local, focal_px, size, size)
    finally:
        for block in created:
            collection = bpy.data.objects if isinstance(block, bpy.types.Object) else (
                bpy.data.meshes if isinstance(block, bpy.types.Mesh) else bpy.data.cameras)
            collection.remove(block)
        bpy.data.scenes.remove(scene)

