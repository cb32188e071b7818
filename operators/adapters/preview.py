"""A framed, lit preview scene and a headless render of it."""

from __future__ import annotations

import math

import bpy
from mathutils import Vector

ENGINES = {"cycles": ("CYCLES",), "eevee": ("BLENDER_EEVEE_NEXT", "BLENDER_EEVEE"),
           "workbench": ("BLENDER_WORKBENCH",)}


def world_bounds(obj: bpy.types.Object, children: bool = True) -> tuple[Vector, Vector]:
    """Bounding box of ``obj`` (and its mesh children: eyes, accessories) in world space.

    Children's world matrices are composed here: for objects made a moment ago, or in a scene that
    is not the context's, Blender has not evaluated ``matrix_world`` yet.
    """
    parts = [(obj, obj.matrix_world)]
    if children:
        parts += [(c, obj.matrix_world @ c.matrix_parent_inverse @ c.matrix_basis)
                  for c in obj.children if c.type == 'MESH']
    corners = [matrix @ Vector(c) for part, matrix in parts for c in part.bound_box]
    low = Vector(tuple(min(c[i] for c in corners) for i in range(3)))
    high = Vector(tuple(max(c[i] for c in corners) for i in range(3)))
    return low, high


def add_camera_and_lights(scene: bpy.types.Scene, target: bpy.types.Object,
                          focal_mm: float = 85.0) -> bpy.types.Object:
    """A portrait camera in front of ``target`` (its face looks along -Y) and three area lights."""
    low, high = world_bounds(target)
    centre = (low + high) / 2
    height = high.z - low.z
    cam_data = bpy.data.cameras.new("Avatar Camera")
    cam_data.lens = focal_mm
    cam_data.sensor_fit = 'VERTICAL'
    distance = 1.15 * height * focal_mm / cam_data.sensor_height
    camera = bpy.data.objects.new("Avatar Camera", cam_data)
    camera.location = (centre.x, low.y - distance, centre.z)
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    for name, offset, energy, size in (("Key", (-0.6, -1.0, 0.5), 30.0, 0.5),
                                       ("Fill", (0.8, -1.0, 0.0), 8.0, 0.8),
                                       ("Rim", (0.3, 1.0, 0.6), 25.0, 0.4)):
        light_data = bpy.data.lights.new(f"Avatar {name} Light", 'AREA')
        light_data.energy = energy
        light_data.size = size
        light = bpy.data.objects.new(light_data.name, light_data)
        light.location = centre + Vector(offset) * (4 * height)
        direction = centre - light.location
        light.rotation_euler = direction.to_track_quat('-Z', 'Y').to_euler()
        scene.collection.objects.link(light)
    return camera


def configure_render(scene: bpy.types.Scene, engine: str = "cycles", resolution=(640, 640),
                     samples: int = 24) -> None:
    """Engine, size and sampling for a quick headless preview."""
    for candidate in ENGINES[engine]:
        try:
            scene.render.engine = candidate
            break
        except TypeError:
            continue
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'PNG'
    if scene.world is None:
        scene.world = bpy.data.worlds.new("Avatar World")
    scene.world.color = (0.05, 0.055, 0.065)
    if bpy.app.version < (5, 0, 0):
        scene.world.use_nodes = True
    background = scene.world.node_tree.nodes.get("Background")
    if background is not None:
        background.inputs["Color"].default_value = (0.05, 0.055, 0.065, 1.0)
    if scene.render.engine == "CYCLES":
        scene.cycles.device = 'CPU'
        scene.cycles.samples = samples
        scene.cycles.use_denoising = True
    elif scene.render.engine == "BLENDER_WORKBENCH":
        scene.display.shading.light = 'STUDIO'
        scene.display.shading.color_type = 'MATERIAL'
    else:
        scene.eevee.taa_render_samples = samples


def render_png(scene: bpy.types.Scene, path: str) -> None:
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
