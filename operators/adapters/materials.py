"""Materials the project makes by nodes: skin, mouth and eyes (no textures of unclear licence)."""

from __future__ import annotations

import bpy


def new_node_material(name: str) -> bpy.types.Material:
    """A material with its default node tree (Blender 5 always has one; 4.x needs use_nodes)."""
    mat = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):
        mat.use_nodes = True
    return mat


def principled_node(tree) -> bpy.types.Node:
    """The material's Principled BSDF; a clear error when it has none."""
    bsdf = next((n for n in tree.nodes if n.type == 'BSDF_PRINCIPLED'), None)
    if bsdf is None:
        from ...emotional_avatar.errors import AvatarError

        raise AvatarError("the material has no Principled BSDF")
    return bsdf


def set_input(node, names: tuple[str, ...], value) -> None:
    """Set the first input that exists: socket names moved between Blender versions."""
    for name in names:
        if name in node.inputs:
            node.inputs[name].default_value = value
            return


SKIN_TONES = ((0.50, 0.27, 0.18), (0.60, 0.35, 0.25))
LIP_TONES = ((0.50, 0.17, 0.15), (0.58, 0.23, 0.21))


LIP_MATERIAL = "Avatar Lips"


def make_lip_material(name: str = LIP_MATERIAL) -> bpy.types.Material:
    """The skin shader with redder tones, and a viewport colour that shows the lips in the solid view."""
    return make_skin_material(name, LIP_TONES, (0.66, 0.27, 0.27))


def make_skin_material(name: str = "Avatar Skin", colours=SKIN_TONES,
                       viewport=(0.78, 0.55, 0.45)) -> bpy.types.Material:
    """Principled skin: two tones mixed by fine noise (mottling), subsurface scattering, soft gloss."""
    mat = new_node_material(name)
    tree = mat.node_tree
    bsdf = principled_node(tree)
    coords = tree.nodes.new("ShaderNodeTexCoord")
    noise = tree.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 45.0
    noise.inputs["Detail"].default_value = 6.0
    tones = tree.nodes.new("ShaderNodeValToRGB")
    tones.color_ramp.elements[0].color = (*colours[0], 1.0)
    tones.color_ramp.elements[1].color = (*colours[1], 1.0)
    tones.color_ramp.elements[0].position = 0.35
    tones.color_ramp.elements[1].position = 0.70
    bump = tree.nodes.new("ShaderNodeBump")
    bump.inputs["Strength"].default_value = 0.04
    links = tree.links
    links.new(coords.outputs["Object"], noise.inputs["Vector"])
    links.new(noise.outputs["Fac"], tones.inputs["Fac"])
    links.new(tones.outputs["Color"], bsdf.inputs["Base Color"])
    links.new(noise.outputs["Fac"], bump.inputs["Height"])
    links.new(bump.outputs["Normal"], bsdf.inputs["Normal"])
    set_input(bsdf, ("Roughness",), 0.48)
    set_input(bsdf, ("Subsurface Weight", "Subsurface"), 0.25)
    set_input(bsdf, ("Subsurface Radius",), (1.0, 0.35, 0.2))
    set_input(bsdf, ("Subsurface Scale",), 0.05)
    set_input(bsdf, ("Specular IOR Level", "Specular"), 0.4)
    mat.diffuse_color = (*viewport, 1.0)                  # Workbench / viewport colour
    return mat


MOUTH_MATERIAL = "Avatar Mouth"
MOUTH_COLOUR = (0.09, 0.025, 0.02, 1.0)
#: the solid view shades flat colours brighter than Cycles lights a cavity: a darker red-brown reads the same there
MOUTH_VIEWPORT = (0.05, 0.015, 0.013, 1.0)


def make_mouth_material(name: str = MOUTH_MATERIAL) -> bpy.types.Material:
    """The inside of the mouth: dark, moist red-brown, so an open mouth reads as a cavity in any light (not
    black: a black hole behind the teeth reads as a void, not as a mouth)."""
    mat = new_node_material(name)
    bsdf = principled_node(mat.node_tree)
    set_input(bsdf, ("Base Color",), MOUTH_COLOUR)
    set_input(bsdf, ("Roughness",), 0.35)
    set_input(bsdf, ("Specular IOR Level", "Specular"), 0.3)
    mat.diffuse_color = MOUTH_VIEWPORT                    # Workbench / viewport colour
    return mat


#: the eye's rings by angle from the front pole (degrees): the sclera up to the iris, whose edge darkens (the
#: limbal ring), the iris lighter towards the pupil, the pupil
EYE_RINGS = ((36.9, (0.85, 0.83, 0.80)), (25.2, (0.80, 0.78, 0.75)), (23.8, (0.16, 0.09, 0.04)),
             (17.3, (0.30, 0.18, 0.08)), (12.8, (0.02, 0.015, 0.01)), (9.9, (0.01, 0.01, 0.01)))


def make_eye_material(name: str = "Avatar Eye") -> bpy.types.Material:
    """Sclera, iris and pupil by angle from the eyeball's front pole, read from its UV map.

    ``uv_sphere``'s v is 1 - angle / 180 degrees, and UVs ride on the vertices: the iris stays where the
    eyeball's mesh is, whatever moves it (the head turn's hook, the gaze keys). Object coordinates did not:
    the hook moves the eye's vertices inside its object, and the iris slid off (Cycles, a few degrees of turn).
    """
    mat = new_node_material(name)
    tree = mat.node_tree
    bsdf = principled_node(tree)
    uv = tree.nodes.new("ShaderNodeUVMap")
    split = tree.nodes.new("ShaderNodeSeparateXYZ")
    ramp = tree.nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.interpolation = 'EASE'
    elements = ramp.color_ramp.elements
    for element, (degrees, colour) in zip((elements[0], elements[1]), (EYE_RINGS[0], EYE_RINGS[-1])):
        element.position, element.color = 1.0 - degrees / 180.0, (*colour, 1.0)
    for degrees, colour in EYE_RINGS[1:-1]:
        elements.new(1.0 - degrees / 180.0).color = (*colour, 1.0)
    links = tree.links
    links.new(uv.outputs["UV"], split.inputs["Vector"])
    links.new(split.outputs["Y"], ramp.inputs["Fac"])
    links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    set_input(bsdf, ("Roughness",), 0.08)
    set_input(bsdf, ("Coat Weight", "Clearcoat"), 0.6)
    mat.diffuse_color = (0.9, 0.9, 0.9, 1.0)              # the sclera; the iris slot is darker (avatar.py)
    return mat


def _plain_material(name: str, colour, roughness: float, specular: float, subsurface: float = 0.0,
                    viewport=None) -> bpy.types.Material:
    """A one-colour Principled material with the same colour in the solid viewport (unless ``viewport``)."""
    mat = new_node_material(name)
    bsdf = principled_node(mat.node_tree)
    set_input(bsdf, ("Base Color",), (*colour, 1.0))
    set_input(bsdf, ("Roughness",), roughness)
    set_input(bsdf, ("Specular IOR Level", "Specular"), specular)
    if subsurface:
        set_input(bsdf, ("Subsurface Weight", "Subsurface"), subsurface)
        set_input(bsdf, ("Subsurface Radius",), (1.0, 0.3, 0.2))
        set_input(bsdf, ("Subsurface Scale",), 0.02)
    mat.diffuse_color = (*(viewport or colour), 1.0)
    return mat


def make_teeth_material(name: str = "Avatar Teeth") -> bpy.types.Material:
    """Enamel: off-white with a warm tint, a little glossy (pure white teeth look false and glow in renders)."""
    return _plain_material(name, (0.62, 0.58, 0.50), 0.28, 0.5, subsurface=0.1, viewport=(0.86, 0.83, 0.76))


def make_gum_material(name: str = "Avatar Gums") -> bpy.types.Material:
    """Gums: moist pink-red."""
    return _plain_material(name, (0.50, 0.13, 0.13), 0.35, 0.45, subsurface=0.2, viewport=(0.72, 0.33, 0.33))


def make_tongue_material(name: str = "Avatar Tongue") -> bpy.types.Material:
    """The tongue: a deeper pink-red than the gums, a little rougher."""
    return _plain_material(name, (0.45, 0.10, 0.10), 0.45, 0.4, subsurface=0.2, viewport=(0.64, 0.26, 0.27))
