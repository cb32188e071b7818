"""Which eyes a render shows open (iris seen) or closed (lids over the eyeball), counted in pixels.

A second render of the same frame, through the scene's camera, with flat colours: each eyeball's iris
(from its UV map, as the eye shader draws it) emits red, its sclera green, everything else black. Pixels
are counted inside each eye's projected disc (the bounding circle of its evaluated vertices: after the
shape keys and the head turn's hook). Renders and benches share it (bench/eye_visibility.py; a baked video's
frames: set the frame, then call ``count_eye_pixels``). Everything it changes is put back.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass

import bpy
import numpy as np
from ...emotional_avatar.errors import AvatarError
from .materials import new_node_material

IRIS_DEGREES = 24.5                 # the iris's edge from the front pole: the eye shader's limbal ring (materials.py)
OPEN_IRIS = 0.02                    # of the eye's disc: an eye whose iris covers more is open
CLOSED_EYE = 0.005                  # of the disc: an eye showing less eyeball (iris and sclera) is closed
DARKER = 0.6                        # an iris pixel is "dark" below this share of the sclera's median brightness
#: an iris is drawn when more of its pixels are dark: the default avatar's open eyes measure 0.38-0.63 (Cycles,
#: bench/eye_visibility.py: 0-18 degrees of head turn, gazes, expressions; the rest is the limbal ring's light edge
#: and the light's highlight), the object-coordinate shader it replaced 0.58 at rest but 0.00-0.05 once the
#: head turned 4 degrees or more
IRIS_DRAWN = 0.3


@dataclass
class EyeCount:
    """One eye's pixels in a frame: inside its projected disc, and how many of them are iris or sclera."""

    name: str
    disc: int
    iris: int
    sclera: int
    iris_offset: tuple[float, float]      # the iris pixels' centroid from the disc's centre, in disc radii (x right, y up)
    iris_dark: float = float("nan")       # with a beauty render: the share of iris pixels darker than the sclera there

    @property
    def is_open(self) -> bool:
        return self.iris > OPEN_IRIS * self.disc

    @property
    def iris_drawn(self) -> bool:
        """With a beauty render: whether the shader drew the iris where the mesh has it (False without one)."""
        return self.iris_dark > IRIS_DRAWN

    @property
    def is_closed(self) -> bool:
        return self.iris + self.sclera < CLOSED_EYE * self.disc


def eyes_of(head: bpy.types.Object) -> list[bpy.types.Object]:
    """The head's eyeballs: mesh children whose material draws the eye (the default avatar's "Avatar Eye.L/R")."""
    return sorted((c for c in head.children if c.type == 'MESH' and c.name.startswith("Avatar Eye")),
                  key=lambda c: c.name)


def _emission(name: str, colour) -> bpy.types.Material:
    mat = new_node_material(name)
    tree = mat.node_tree
    tree.nodes.clear()
    emit = tree.nodes.new("ShaderNodeEmission")
    emit.inputs["Color"].default_value = (*colour, 1.0)
    out = tree.nodes.new("ShaderNodeOutputMaterial")
    tree.links.new(emit.outputs["Emission"], out.inputs["Surface"])
    return mat


def _eye_mask_material() -> bpy.types.Material:
    """Red where the UV's v says iris (v > 1 - IRIS_DEGREES / 180: uv_sphere's v is linear in the angle), else green."""
    mat = _emission("EA eye mask", (0.0, 1.0, 0.0))
    tree = mat.node_tree
    uv = tree.nodes.new("ShaderNodeUVMap")
    split = tree.nodes.new("ShaderNodeSeparateXYZ")
    iris = tree.nodes.new("ShaderNodeMath")
    iris.operation = 'GREATER_THAN'
    iris.inputs[1].default_value = 1.0 - IRIS_DEGREES / 180.0
    mix = tree.nodes.new("ShaderNodeMix")
    mix.data_type = 'RGBA'
    socket = {s.identifier: s for s in mix.inputs}            # by identifier: the names repeat per data type
    socket["A_Color"].default_value = (0.0, 1.0, 0.0, 1.0)
    socket["B_Color"].default_value = (1.0, 0.0, 0.0, 1.0)
    emit = next(n for n in tree.nodes if n.type == 'EMISSION')
    links = tree.links
    links.new(uv.outputs["UV"], split.inputs["Vector"])
    links.new(split.outputs["Y"], iris.inputs[0])
    links.new(iris.outputs["Value"], socket["Factor_Float"])
    links.new(next(s for s in mix.outputs if s.identifier == "Result_Color"), emit.inputs["Color"])
    return mat


def _projected_disc(scene, eye: bpy.types.Object, size: tuple[int, int]) -> tuple[np.ndarray, float]:
    """(centre (2,) in pixels from the top-left, radius in pixels) of the eye's evaluated vertices on screen."""
    from bpy_extras.object_utils import world_to_camera_view

    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = eye.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        points = [world_to_camera_view(scene, scene.camera, evaluated.matrix_world @ v.co) for v in mesh.vertices]
    finally:
        evaluated.to_mesh_clear()
    xy = np.array([(p.x * size[0], (1.0 - p.y) * size[1]) for p in points])
    low, high = xy.min(axis=0), xy.max(axis=0)
    return (low + high) / 2, float(np.max(high - low) / 2)


class _MaskPass:
    """Swap every mesh's materials for the flat mask colours and the render for a quick exact one; undo on exit."""

    def __init__(self, scene, eyes):
        self.scene, self.eyes = scene, set(eyes)

    def __enter__(self):
        scene, render = self.scene, self.scene.render
        self.black, self.mask = _emission("EA mask black", (0.0, 0.0, 0.0)), _eye_mask_material()
        self.slots = [(slot, slot.material) for obj in scene.objects if obj.type == 'MESH' for slot in obj.material_slots]
        for obj in scene.objects:
            if obj.type == 'MESH':
                for slot in obj.material_slots:
                    slot.material = self.mask if obj in self.eyes else self.black
        self.settings = (render.engine, render.film_transparent, render.filepath, scene.view_settings.view_transform,
                         scene.view_settings.look, render.image_settings.file_format)
        render.engine, render.film_transparent = 'CYCLES', True
        scene.view_settings.view_transform, scene.view_settings.look = 'Standard', 'None'
        render.image_settings.file_format = 'PNG'
        cycles = scene.cycles
        self.cycles = (cycles.samples, cycles.use_denoising, cycles.filter_width, cycles.max_bounces,
                       cycles.use_adaptive_sampling)
        cycles.samples, cycles.use_denoising, cycles.filter_width, cycles.max_bounces = 1, False, 0.01, 0
        cycles.use_adaptive_sampling = False
        return self

    def __exit__(self, *exc):
        scene, render = self.scene, self.scene.render
        for slot, material in self.slots:
            slot.material = material
        (render.engine, render.film_transparent, render.filepath, scene.view_settings.view_transform,
         scene.view_settings.look, render.image_settings.file_format) = self.settings
        cycles = scene.cycles
        (cycles.samples, cycles.use_denoising, cycles.filter_width, cycles.max_bounces,
         cycles.use_adaptive_sampling) = self.cycles
        bpy.data.materials.remove(self.black)
        bpy.data.materials.remove(self.mask)
        return False


def render_eye_mask(scene, eyes) -> np.ndarray:
    """The mask pass: an (h, w, 3) uint8 RGB image, iris red, sclera green, the rest black."""
    import cv2

    with _MaskPass(scene, eyes), tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "eye_mask.png")
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True, scene=scene.name)
        return cv2.cvtColor(cv2.imread(path, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def _iris_dark(beauty: np.ndarray, iris: np.ndarray, sclera: np.ndarray) -> float:
    """Share of the iris pixels that the beauty render shows darker than DARKER x its sclera's median."""
    if not iris.any() or not sclera.any():
        return float("nan")
    brightness = beauty[..., :3].astype(np.float64).mean(axis=2)
    return float(np.mean(brightness[iris] < DARKER * np.median(brightness[sclera])))


def count_eye_pixels(scene: bpy.types.Scene, head: bpy.types.Object, beauty: np.ndarray | None = None) -> list[EyeCount]:
    """Iris and sclera pixels of each of ``head``'s eyes in the frame ``scene``'s camera sees now.

    One extra Cycles render at 1 sample (well under a second at a few hundred pixels). With ``beauty``, the
    frame as rendered (h, w, 3 or 4; same size), ``iris_dark`` says whether the eye shader drew the iris
    where the mesh has it (near 1) or a blank eyeball (near 0). Raises AvatarError when the scene has no
    camera or the head no eyes, or ``beauty`` is not the render's size.
    """
    eyes = eyes_of(head)
    if scene.camera is None or not eyes:
        raise AvatarError("counting eye pixels needs a scene camera and a head with eyes")
    bpy.context.view_layer.update()
    image = render_eye_mask(scene, eyes)
    h, w = image.shape[:2]
    if beauty is not None and beauty.shape[:2] != (h, w):
        raise AvatarError(f"the beauty render is {beauty.shape[1]}x{beauty.shape[0]}, the frame {w}x{h}")
    red = (image[..., 0] > 128) & (image[..., 1] < 64)
    green = (image[..., 1] > 128) & (image[..., 0] < 64)
    ys, xs = np.mgrid[0:h, 0:w]
    counts = []
    for eye in eyes:
        centre, radius = _projected_disc(scene, eye, (w, h))
        disc = (xs + 0.5 - centre[0]) ** 2 + (ys + 0.5 - centre[1]) ** 2 <= radius ** 2
        iris = red & disc
        offset = (0.0, 0.0)
        if iris.any():
            offset = (float((xs[iris].mean() + 0.5 - centre[0]) / radius),
                      float((centre[1] - ys[iris].mean() - 0.5) / radius))
        sclera = green & disc
        dark = float("nan") if beauty is None else _iris_dark(beauty, iris, sclera)
        counts.append(EyeCount(eye.name, int(disc.sum()), int(iris.sum()), int(sclera.sum()), offset, dark))
    return counts
