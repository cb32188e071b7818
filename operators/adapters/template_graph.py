"""Emotional templates in the avatar's material: a node group "EA Templates" between the skin's Base Color
source and the Principled BSDF, mixing in each aligned template by ``weight x template alpha``.

The group's inputs Happy / Angry / Surprised / Sad are the mix weights that live mode sets and bakes key
(on ``material.node_tree``). What the group replaced (the links into Base Color and Roughness) is recorded
on the material, so removing the templates gives back exactly the material the user had.
"""

from __future__ import annotations

import json
import time

import numpy as np
import bpy

from ...emotional_avatar.animation import EXPRESSIONS
from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.templates import align_template
from .materials import principled_node
from .handles import place_avatar_handles
from .keyframes import BAKE_ACTION_SUFFIX
from .meshes import polymesh_from_mesh
from .rig import known_handle_vertices

GROUP_NAME = "EA Templates"
NODE_NAME = "EA Templates"
PROP = "emotional_avatar_templates"
INPUTS = {"happy": "Happy", "angry": "Angry", "surprised": "Surprised", "sad": "Sad"}
PAINT_ROUGHNESS = 0.32                  # greasepaint is glossier than skin
TEXTURE_SIZE = 1024


# -- which vertices are the handles ---------------------------------------------------------------
def handle_vertices_for(obj: bpy.types.Object) -> np.ndarray:
    """The set-up rig's handles; else the default avatar's known handles; else render-detect-raycast."""
    known = known_handle_vertices(obj)
    if known is not None:
        return known
    return place_avatar_handles(obj).vertices


# -- images ---------------------------------------------------------------------------------------
def image_from_rgba(name: str, rgba: np.ndarray) -> bpy.types.Image:
    """A packed sRGB image from (h, w, 4) uint8 RGBA whose row 0 is the top."""
    h, w = rgba.shape[:2]
    image = bpy.data.images.new(name, w, h, alpha=True)
    image.colorspace_settings.name = 'sRGB'
    image.alpha_mode = 'STRAIGHT'
    image.pixels.foreach_set((rgba[::-1].astype(np.float32) / 255.0).ravel())
    image.pack()
    return image


# -- the node group -------------------------------------------------------------------------------
def _socket(node, identifier: str, outputs: bool = False):
    return next(s for s in (node.outputs if outputs else node.inputs) if s.identifier == identifier)


def _mix(nodes, data_type: str):
    mix = nodes.new("ShaderNodeMix")
    mix.data_type = data_type
    mix.clamp_factor = True
    return mix


def build_group(aligned: dict, uv_map: str, roughness: float | None) -> tuple[bpy.types.NodeTree, list]:
    """The "EA Templates" group for ``aligned`` (emotion -> AlignedTemplate); returns (group, images)."""
    group = bpy.data.node_groups.new(GROUP_NAME, "ShaderNodeTree")
    iface = group.interface
    iface.new_socket("Skin", in_out='INPUT', socket_type='NodeSocketColor').default_value = (0.8, 0.6, 0.5, 1.0)
    rough_in = iface.new_socket("Roughness", in_out='INPUT', socket_type='NodeSocketFloat')
    rough_in.default_value, rough_in.min_value, rough_in.max_value = 0.5, 0.0, 1.0
    for emotion in EXPRESSIONS:
        s = iface.new_socket(INPUTS[emotion], in_out='INPUT', socket_type='NodeSocketFloat')
        s.default_value, s.min_value, s.max_value = 0.0, 0.0, 1.0
        try:
            s.subtype = 'FACTOR'                        # a slider in the UI (settable from Blender 4.2 on)
        except (AttributeError, TypeError):
            pass
    iface.new_socket("Color", in_out='OUTPUT', socket_type='NodeSocketColor')
    iface.new_socket("Roughness", in_out='OUTPUT', socket_type='NodeSocketFloat')
    nodes, links = group.nodes, group.links
    g_in, g_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    g_in.location, g_out.location = (-900, 0), (900, 0)
    uv = nodes.new("ShaderNodeUVMap")
    uv.uv_map = uv_map
    uv.location = (-900, -300)
    colour = g_in.outputs["Skin"]
    rough = g_in.outputs["Roughness"]
    images = []
    for k, (emotion, template) in enumerate(aligned.items()):
        y = -300 * k
        u0, v0, u1, v1 = template.uv_box
        mapping = nodes.new("ShaderNodeMapping")       # face box of the UV map -> 0..1 of the image
        mapping.vector_type = 'POINT'
        mapping.inputs["Scale"].default_value = (1 / (u1 - u0), 1 / (v1 - v0), 1.0)
        mapping.inputs["Location"].default_value = (-u0 / (u1 - u0), -v0 / (v1 - v0), 0.0)
        mapping.location = (-650, y)
        image = image_from_rgba(f"EA template {emotion} ({template.name})", template.image)
        images.append(image)
        tex = nodes.new("ShaderNodeTexImage")
        tex.image, tex.extension, tex.interpolation = image, 'CLIP', 'Linear'
        tex.label = f"{INPUTS[emotion]}: {template.name}"
        tex.location = (-400, y)
        weight = nodes.new("ShaderNodeMath")
        weight.operation, weight.use_clamp = 'MULTIPLY', True
        weight.location = (-100, y)
        mix = _mix(nodes, 'RGBA')
        mix.location = (150, y)
        links.new(uv.outputs["UV"], mapping.inputs["Vector"])
        links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
        links.new(g_in.outputs[INPUTS[emotion]], weight.inputs[0])
        links.new(tex.outputs["Alpha"], weight.inputs[1])
        links.new(weight.outputs["Value"], _socket(mix, "Factor_Float"))
        links.new(colour, _socket(mix, "A_Color"))
        links.new(tex.outputs["Color"], _socket(mix, "B_Color"))
        colour = _socket(mix, "Result_Color", outputs=True)
        if roughness is not None:
            mix_r = _mix(nodes, 'FLOAT')
            mix_r.location = (400, y)
            links.new(weight.outputs["Value"], _socket(mix_r, "Factor_Float"))
            links.new(rough, _socket(mix_r, "A_Float"))
            _socket(mix_r, "B_Float").default_value = roughness
            rough = _socket(mix_r, "Result_Float", outputs=True)
    links.new(colour, g_out.inputs["Color"])
    links.new(rough, g_out.inputs["Roughness"])
    return group, images


def _source(socket):
    """[node name, output identifier] feeding ``socket``, or None."""
    if not socket.is_linked:
        return None
    link = socket.links[0]
    return [link.from_node.name, link.from_socket.identifier]


def _skin_material(obj: bpy.types.Object) -> bpy.types.Material:
    for mat in obj.data.materials:
        tree = mat.node_tree if mat is not None else None
        if tree is not None and any(n.type == 'BSDF_PRINCIPLED' for n in tree.nodes):
            return mat
    raise AvatarError(f"'{obj.name}' has no node material with a Principled BSDF")


def _insert_before(tree, node, source, group_input: str, group_output: str, target) -> None:
    """Put the group ``node`` between the BSDF socket ``target`` and what fed it: ``source`` (node name,
    socket identifier) is linked into the group's ``group_input``, or the socket's own value copied there."""
    if source:
        tree.links.new(_socket(tree.nodes[source[0]], source[1], outputs=True), node.inputs[group_input])
    else:
        node.inputs[group_input].default_value = target.default_value
    tree.links.new(node.outputs[group_output], target)


def insert_group(mat: bpy.types.Material, group: bpy.types.NodeTree, images, choices: dict,
                 roughness: bool) -> bpy.types.Node:
    """Put ``group`` between the Base Color (and Roughness) sources and the BSDF; record what it replaced."""
    tree = mat.node_tree
    bsdf = principled_node(tree)
    base, rough = bsdf.inputs["Base Color"], bsdf.inputs["Roughness"]
    record = {"format": 1, "group": group.name, "bsdf": bsdf.name, "images": [i.name for i in images],
              "base_color_from": _source(base), "roughness_from": _source(rough) if roughness else None,
              "roughness": roughness, "templates": choices}
    node = tree.nodes.new("ShaderNodeGroup")
    node.node_tree = group
    node.name = node.label = NODE_NAME
    node.location = (bsdf.location.x - 260, bsdf.location.y + 40)
    node.width = 200
    _insert_before(tree, node, record["base_color_from"], "Skin", "Color", base)
    if roughness:
        _insert_before(tree, node, record["roughness_from"], "Roughness", "Roughness", rough)
    record["node"] = node.name
    mat[PROP] = json.dumps(record)
    return node


def remove_templates(obj: bpy.types.Object) -> int:
    """Take the templates out of every material of ``obj``; returns how many materials had them."""
    count = 0
    for mat in obj.data.materials:
        if mat is None or PROP not in mat:
            continue
        record = json.loads(mat[PROP])
        tree = mat.node_tree
        node = tree.nodes.get(record.get("node", NODE_NAME))
        bsdf = tree.nodes.get(record["bsdf"])
        if node is not None:
            tree.nodes.remove(node)
        if bsdf is not None:
            for target, key in (("Base Color", "base_color_from"), ("Roughness", "roughness_from")):
                src = record.get(key)
                if src and src[0] in tree.nodes:
                    tree.links.new(_socket(tree.nodes[src[0]], src[1], outputs=True), bsdf.inputs[target])
        _drop_keys(tree)
        group = bpy.data.node_groups.get(record["group"])
        if group is not None and group.users == 0:
            bpy.data.node_groups.remove(group)
        for name in record["images"]:
            image = bpy.data.images.get(name)
            if image is not None and image.users == 0:
                bpy.data.images.remove(image)
        del mat[PROP]
        count += 1
    return count


def _drop_keys(tree) -> None:
    """Remove baked template keys (fcurves on the group node) from the node tree's action."""
    anim = tree.animation_data
    if anim is None or anim.action is None:
        return
    action = anim.action
    prefix = f'nodes["{NODE_NAME}"]'
    fcurves = _fcurves(action, anim)
    for fcurve in [f for f in fcurves if f.data_path.startswith(prefix)]:
        fcurves.remove(fcurve)
    if not any(True for _ in _fcurves(action, anim)) and action.name.endswith(BAKE_ACTION_SUFFIX):
        tree.animation_data_clear()
        if action.users == 0:
            bpy.data.actions.remove(action)


def _fcurves(action, anim):
    if hasattr(action, "fcurves") and bpy.app.version < (5, 0, 0):
        return action.fcurves
    from bpy_extras.anim_utils import action_get_channelbag_for_slot   # Blender 4.4 on: not at the top

    bag = action_get_channelbag_for_slot(action, anim.action_slot)
    return bag.fcurves if bag is not None else []


def apply_templates(obj: bpy.types.Object, templates: dict, roughness: bool = True,
                    size: int = TEXTURE_SIZE, progress=lambda done: None) -> dict:
    """Align ``templates`` (emotion -> core Template) to ``obj``'s UVs and mix them into its skin material.

    Everything is computed before the material changes; re-applying replaces earlier templates.
    ``progress(done)`` follows each aligned template (then one more step for the material).
    Returns a report: per emotion the alignment figures, plus the total seconds.
    """
    t0 = time.perf_counter()
    if obj is None or obj.type != 'MESH':
        raise AvatarError("select the avatar's face mesh first")
    unknown = set(templates) - set(EXPRESSIONS)
    if unknown:
        raise AvatarError(f"unknown emotions {sorted(unknown)}: use {', '.join(EXPRESSIONS)}")
    if not templates:
        raise AvatarError("choose at least one template")
    mat = _skin_material(obj)
    if obj.data.uv_layers.active is None:
        raise AvatarError(f"'{obj.name}' has no UV map: unwrap it first")
    mesh = polymesh_from_mesh(obj.data)
    handles = handle_vertices_for(obj)
    aligned = {}
    for emotion in (e for e in EXPRESSIONS if e in templates):
        aligned[emotion] = align_template(templates[emotion], mesh, handles, size)
        progress(len(aligned))
    t_align = time.perf_counter() - t0
    remove_templates(obj)
    group, images = build_group(aligned, obj.data.uv_layers.active.name, PAINT_ROUGHNESS if roughness else None)
    insert_group(mat, group, images, {e: a.name for e, a in aligned.items()}, roughness)
    return {"templates": {e: a.report for e, a in aligned.items()}, "align_seconds": t_align,
            "seconds": time.perf_counter() - t0, "material": mat.name, "aligned": aligned}
