"""Renders of the default avatar driven into an expression by its ARKit face units, for evaluation.

A plain helper (no operator): it builds its own scene with the default avatar and its default eyebrows,
the preview camera and lights (``preview.py``), and renders one image per call with the given face-unit
weights, head pose and light. Used by ``bench/avatar_renders.py`` and the round-trip test; the user's
scenes are never touched.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import bpy
from mathutils import Matrix, Vector

from ...emotional_avatar.errors import AvatarError
from .accessories import add_default_accessories
from .avatar import add_default_avatar
from .materials import MOUTH_MATERIAL
from .preview import add_camera_and_lights, configure_render, world_bounds
from .rig_setup import write_accessory_keys_for

# studio lights shipped with both Blender 4.5 and 5.x (Workbench's light variations)
STUDIO_LIGHTS = ("Default", "basic.sl", "outdoor.sl", "paint.sl", "rim.sl", "studio.sl")

# What the studio's avatar looks like: part of the key of cached renders (bench/avatar_renders.py), so a
# change here is never mixed with renders of the old look. 2: with the default eyebrows; 3: the inside of
# the mouth dark (it was lit skin, which FaceMesh took for a closed mouth).
STUDIO_VERSION = 3


@dataclass(frozen=True)
class Light:
    """One lighting set-up.

    Cycles: the key light's energy factor, azimuth and elevation offset (degrees, around the head), the
    fill's energy factor and a colour temperature (kelvin) for all lights. Workbench: a studio light,
    its rotation about Z (degrees) and the skin's flat colour (RGB 0..1) it lights (eyebrows stay dark).
    """

    key_energy: float = 1.0
    key_azimuth: float = 0.0
    key_elevation: float = 0.0
    fill_energy: float = 1.0
    kelvin: float = 5500.0
    studio_light: str = "Default"
    studio_rotation: float = 0.0
    surface: tuple[float, float, float] = (0.78, 0.55, 0.45)


def kelvin_to_rgb(kelvin: float) -> tuple[float, float, float]:
    """Approximate colour of a black body (Tanner Helland's fit), 1000-40000 K, as linear-ish RGB 0..1."""
    t = min(max(kelvin, 1000.0), 40000.0) / 100.0
    red = 255.0 if t <= 66 else 329.698727446 * (t - 60) ** -0.1332047592
    green = (99.4708025861 * math.log(t) - 161.1195681661 if t <= 66
             else 288.1221695283 * (t - 60) ** -0.0755148492)
    blue = 255.0 if t >= 66 else (0.0 if t <= 19 else 138.5177312231 * math.log(t - 10) - 305.0447927307)
    return tuple(min(max(c, 0.0), 255.0) / 255.0 for c in (red, green, blue))


class ExpressionStudio:
    """A throw-away scene with the default avatar and its eyebrows; ``render`` poses, lights and renders it.

    ``engine`` is "workbench" or "cycles" (a few samples, denoised); the scene is removed by ``close``.
    Workbench shows material colours, so the brows are dark on any skin colour; the brows carry the
    counterpart of every face key (as Add Default Accessories makes them), set with the face's.
    """

    def __init__(self, engine: str = "workbench", size: int = 384, samples: int = 8):
        self.engine = engine
        self.scene = bpy.data.scenes.new(f"EA expression render ({engine})")
        self.head = add_default_avatar(self.scene.collection)
        self.rest_matrix = self.head.matrix_world.copy()
        self.accessories = add_default_accessories(self.head, ("eyebrows",))
        write_accessory_keys_for(self.head)
        add_camera_and_lights(self.scene, self.head)
        configure_render(self.scene, engine, (size, size), samples)      # Workbench: material colours
        self.keys = self.head.data.shape_keys.key_blocks
        # the materials that take the Light's skin colour in Workbench: skin and eyes (the eyes were the
        # skin's colour when Workbench rendered one colour for everything; kept so, as before), not the mouth
        self.skin_materials = [m for o in (self.head, *self.head.children) if o not in self.accessories
                               for m in o.data.materials
                               if m is not None and not m.name.startswith(MOUTH_MATERIAL)]
        low, high = world_bounds(self.head)
        height = high.z - low.z
        # the head turns about the top of the neck, not its bounding-box centre
        self.pivot = Vector(((low.x + high.x) / 2, (low.y + high.y) / 2, low.z + 0.3 * height))
        self.centre = (low + high) / 2
        self.height = height
        # by name without Blender's ".001" suffix (a second studio's lights get one)
        self.lights = {o.name.split(".")[0].split()[1]: o for o in self.scene.objects if o.type == 'LIGHT'}
        self.base = {name: (obj.location.copy(), obj.data.energy) for name, obj in self.lights.items()}

    def set_units(self, weights: dict[str, float]) -> None:
        """Set the ARKit face-unit shape keys (all others to 0), on the face and its eyebrows."""
        unknown = sorted(set(weights) - set(self.keys.keys()))
        if unknown:
            raise AvatarError(f"the default avatar has no face units {unknown}")
        for keys in (self.keys, *(a.data.shape_keys.key_blocks for a in self.accessories)):
            for key in keys[1:]:
                key.value = float(weights.get(key.name, 0.0))

    def set_pose(self, yaw: float = 0.0, pitch: float = 0.0, roll: float = 0.0) -> None:
        """Turn the head (degrees): yaw about world Z (+ = to the avatar's left), pitch about X (+ = chin up),
        roll about the camera axis Y."""
        rotation = (Matrix.Rotation(math.radians(yaw), 4, 'Z') @ Matrix.Rotation(math.radians(pitch), 4, 'X')
                    @ Matrix.Rotation(math.radians(roll), 4, 'Y'))
        self.head.matrix_world = (Matrix.Translation(self.pivot) @ rotation @ Matrix.Translation(-self.pivot)
                                  @ self.rest_matrix)

    def set_light(self, light: Light) -> None:
        if self.engine == "workbench":
            shading = self.scene.display.shading
            shading.light = 'STUDIO'
            shading.studio_light = light.studio_light
            shading.use_world_space_lighting = True
            shading.studiolight_rotate_z = math.radians(light.studio_rotation)
            for material in self.skin_materials:
                material.diffuse_color = (*light.surface, 1.0)
            return
        colour = kelvin_to_rgb(light.kelvin)
        for name, obj in self.lights.items():
            location, energy = self.base[name]
            offset = location - self.centre
            factor = 1.0
            if name == "Key":
                offset = (Matrix.Rotation(math.radians(light.key_azimuth), 3, 'Z')
                          @ Matrix.Rotation(math.radians(light.key_elevation), 3, 'X') @ offset)
                factor = light.key_energy
            elif name == "Fill":
                factor = light.fill_energy
            obj.location = self.centre + offset
            obj.rotation_euler = (self.centre - obj.location).to_track_quat('-Z', 'Y').to_euler()
            obj.data.energy = energy * factor
            obj.data.color = colour

    def render(self, path: str | None = None):
        """Render the current state; returns RGB uint8 (h, w, 3). Writes a PNG at ``path`` if given."""
        import cv2

        target = path or os.path.join(tempfile.mkdtemp(prefix="ea_expr_"), "render.png")
        self.scene.render.filepath = target
        bpy.ops.render.render(write_still=True, scene=self.scene.name)
        bgr = cv2.imread(target)
        if path is None:
            os.remove(target)
            os.rmdir(os.path.dirname(target))
        if bgr is None:
            raise AvatarError("the expression render could not be read back")
        return bgr[:, :, ::-1].copy()

    def close(self) -> None:
        """Remove the scene and everything it created."""
        objects = [self.head, *self.head.children, self.scene.camera, *self.lights.values()]
        meshes = {o.data for o in objects if o.type == 'MESH'}
        materials = {m for mesh in meshes for m in mesh.materials if m is not None}
        camera, lights, world = self.scene.camera.data, [o.data for o in self.lights.values()], self.scene.world
        for obj in objects:
            bpy.data.objects.remove(obj)
        for collection, blocks in ((bpy.data.meshes, meshes), (bpy.data.cameras, [camera]),
                                   (bpy.data.lights, lights), (bpy.data.materials, materials)):
            for block in blocks:
                if block.users == 0:
                    collection.remove(block)
        bpy.data.scenes.remove(self.scene)
        if world is not None and world.users == 0:
            bpy.data.worlds.remove(world)
