"""Emotional templates in Blender: the node group, add/remove, operators, renders, live and bake."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import bpy

from emotional_avatar.errors import AvatarError
from emotional_avatar.templates import builtin_template
from emotional_avatar.templates.avatar import default_handle_vertices
from emotional_avatar.templates.uv import handle_uvs
from templatedata import cylindrical_uvs, face_vertices, vertex_uvs

EMOTION_KEYS = ("EA happy", "EA angry", "EA surprised", "EA sad")


def _ops(ext, name):
    return importlib.import_module(f"{ext.__name__}.operators.{name}")


@pytest.fixture
def raise_errors(ext, monkeypatch):
    base = _ops(ext, "base")
    monkeypatch.setattr(base.AvatarOperator, "raise_errors", True)


@pytest.fixture
def head(ext, empty_scene):
    return _ops(ext, "adapters.avatar").add_default_avatar(empty_scene.collection)


def _value(v):
    try:
        return tuple(round(float(x), 6) for x in v)
    except TypeError:
        return round(float(v), 6) if isinstance(v, float) else v


def snapshot(mat) -> dict:
    """Everything about a material's nodes that templates could disturb."""
    tree = mat.node_tree
    nodes = {}
    for n in tree.nodes:
        inputs = tuple((s.identifier, _value(s.default_value)) for s in n.inputs if hasattr(s, "default_value"))
        nodes[n.name] = (n.bl_idname, tuple(round(c, 3) for c in n.location), inputs)
    links = {(l.from_node.name, l.from_socket.identifier, l.to_node.name, l.to_socket.identifier) for l in tree.links}
    return {"nodes": nodes, "links": links, "props": set(mat.keys()), "groups": set(bpy.data.node_groups.keys()),
            "images": set(bpy.data.images.keys()), "anim": tree.animation_data is not None}


def test_add_then_remove_leaves_the_material_exactly_as_it_was(ext, head, raise_errors):
    mat = head.data.materials[0]
    before = snapshot(mat)
    bpy.context.view_layer.objects.active = head
    assert bpy.ops.avatar.apply_templates() == {'FINISHED'}
    during = snapshot(mat)
    assert "EA Templates" in during["nodes"] and during["links"] != before["links"]
    tree = mat.node_tree
    bsdf = next(n for n in tree.nodes if n.type == 'BSDF_PRINCIPLED')
    assert bsdf.inputs["Base Color"].links[0].from_node.name == "EA Templates"
    assert bsdf.inputs["Roughness"].links[0].from_node.name == "EA Templates"
    group = tree.nodes["EA Templates"].node_tree
    assert sum(n.type == 'TEX_IMAGE' for n in group.nodes) == 4
    assert all(i.packed_file is not None for i in bpy.data.images if i.name.startswith("EA template"))
    assert bpy.ops.avatar.apply_templates(sad='NONE') == {'FINISHED'}          # re-apply replaces
    assert sum(n.type == 'TEX_IMAGE' for n in tree.nodes["EA Templates"].node_tree.nodes) == 3
    assert bpy.ops.avatar.remove_templates() == {'FINISHED'}
    assert snapshot(mat) == before
    assert bpy.ops.avatar.remove_templates() == {'CANCELLED'}


def test_a_plain_colour_material_is_restored_too(ext, head):
    tp = _ops(ext, "adapters.template_graph")
    mat = head.data.materials[0]
    tree = mat.node_tree
    bsdf = next(n for n in tree.nodes if n.type == 'BSDF_PRINCIPLED')
    for link in list(bsdf.inputs["Base Color"].links):
        tree.links.remove(link)
    bsdf.inputs["Base Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    before = snapshot(mat)
    tp.apply_templates(head, {"angry": builtin_template("kumadori")})
    node = tree.nodes["EA Templates"]
    assert _value(node.inputs["Skin"].default_value) == _value((0.2, 0.4, 0.6, 1.0))
    assert tp.remove_templates(head) == 1
    assert snapshot(mat) == before


def test_bad_user_template_is_a_clear_error(ext, head, tmp_path):
    import cv2

    path = tmp_path / "flat.png"
    cv2.imwrite(str(path), np.full((64, 64, 3), 128, np.uint8))
    bpy.context.view_layer.objects.active = head
    before = snapshot(head.data.materials[0])
    # the operator reports the one-line reason (bpy.ops turns an ERROR report into RuntimeError)
    with pytest.raises(RuntimeError, match="flat.png has no alpha channel"):
        bpy.ops.avatar.apply_templates(angry='FILE', angry_image=str(path))
    with pytest.raises(RuntimeError, match="choose an image file for sad"):
        bpy.ops.avatar.apply_templates(sad='FILE')
    assert snapshot(head.data.materials[0]) == before


def test_mesh_without_uvs_is_refused(ext, head):
    tp = _ops(ext, "adapters.template_graph")
    head.data.uv_layers.remove(head.data.uv_layers[0])
    with pytest.raises(AvatarError, match="no UV map"):
        tp.apply_templates(head, {"angry": builtin_template("kumadori")})


# -- renders --------------------------------------------------------------------------------------
RES = 200


def _render(ext, scene, path) -> np.ndarray:
    import cv2

    _ops(ext, "adapters.preview").render_png(scene, str(path))
    return cv2.imread(str(path))[:, :, ::-1].astype(np.float64)


def _setup_render(ext, scene, target):
    preview = _ops(ext, "adapters.preview")
    preview.add_camera_and_lights(scene, target)
    preview.configure_render(scene, "cycles", (RES, RES), 8)
    scene.cycles.use_denoising = False
    scene.cycles.seed = 7


def _pixels(scene, obj, vertices) -> np.ndarray:
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    out = []
    for v in vertices:
        p = world_to_camera_view(scene, scene.camera, obj.matrix_world @ Vector(obj.data.vertices[int(v)].co))
        out.append((int(p.x * RES), int((1 - p.y) * RES)))
    return np.clip(np.array(out), 0, RES - 1)


def _paint_and_skin(ext, obj, aligned, handles):
    """Visible face vertices under opaque paint, and ones far from any paint (alpha dilated by 15 texels)."""
    import cv2

    from emotional_avatar.templates.align import AlignedTemplate
    from emotional_avatar.templates.uv import handle_uvs as huv

    mesh = _ops(ext, "adapters.meshes").polymesh_from_mesh(obj.data)
    verts = face_vertices(mesh, handles)
    uv = vertex_uvs(mesh, verts, huv(mesh, handles))
    ok = ~np.isnan(uv[:, 0])
    verts, uv = verts[ok], uv[ok]
    alpha = aligned.sample(uv)[:, 3]
    grown = aligned.image.copy()
    grown[..., 3] = cv2.dilate(grown[..., 3], np.ones((31, 31), np.uint8))
    far = AlignedTemplate("grown", None, grown, aligned.uv_box, {}).sample(uv)[:, 3] == 0
    return verts[alpha > 0.8], verts[far]


def test_renders_show_the_kumadori_in_its_place_and_leave_the_skin(ext, head, empty_scene, tmp_path):
    tp = _ops(ext, "adapters.template_graph")
    assert all(k.value == 0.0 for k in list(head.data.shape_keys.key_blocks)[1:]), "the avatar starts neutral"
    report = tp.apply_templates(head, {"angry": builtin_template("kumadori"), "sad": builtin_template("tears")})
    _setup_render(ext, empty_scene, head)
    channels = _ops(ext, "adapters.template_channels").TemplateChannels(head)
    renders = {}
    for weight in (0.0, 0.5, 1.0):
        channels.set({"EA angry": weight, "EA sad": 0.0})
        renders[weight] = _render(ext, empty_scene, tmp_path / f"angry_{weight}.png")
    handles = default_handle_vertices()
    paint, skin = _paint_and_skin(ext, head, report["aligned"]["angry"], handles)
    paint_px, skin_px = _pixels(empty_scene, head, paint), _pixels(empty_scene, head, skin)
    assert len(paint_px) > 50 and len(skin_px) > 50

    def redness(img, px):
        rgb = img[px[:, 1], px[:, 0]]
        return (rgb[:, 0] - rgb[:, 1]).mean()

    neutral, half, full = (redness(renders[w], paint_px) for w in (0.0, 0.5, 1.0))
    print(f"redness (R-G) under the strokes: {neutral:.1f} / {half:.1f} / {full:.1f} at 0 / 50 / 100 %")
    assert full - neutral > 60, (neutral, half, full)                 # crimson where the strokes are
    assert 0.25 < (half - neutral) / (full - neutral) < 0.8            # a smooth intermediate state
    skin_change = np.abs(renders[1.0] - renders[0.0])[skin_px[:, 1], skin_px[:, 0]].mean()
    print(f"skin away from the paint: mean |change| {skin_change:.3f} over {len(skin_px)} vertices")
    assert skin_change < 1.0, skin_change                               # the skin elsewhere is unchanged
    # and sadness at zero weight changed nothing: its streaks would be blue
    at = (paint_px[:, 1], paint_px[:, 0])
    blue = renders[1.0][at][:, 2].mean() - renders[0.0][at][:, 2].mean()
    assert blue < 0


def test_a_second_differently_unwrapped_mesh_gets_the_same_paint(ext, head, empty_scene, tmp_path):
    tp = _ops(ext, "adapters.template_graph")
    other = head.copy()
    other.data = head.data.copy()
    other.data.materials[0] = head.data.materials[0].copy()
    empty_scene.collection.objects.link(other)
    mesh = _ops(ext, "adapters.meshes").polymesh_from_mesh(other.data)
    layer = other.data.uv_layers.new(name="Cylinder")
    layer.data.foreach_set("uv", cylindrical_uvs(mesh.vertices, mesh.corner_verts, mesh.loop_starts,
                                                 mesh.loop_totals).astype(np.float32).ravel())
    other.data.uv_layers.active = layer
    layer.active_render = True
    for obj in (head, other):
        tp.apply_templates(obj, {"angry": builtin_template("kumadori")})
    _setup_render(ext, empty_scene, head)
    masks = []
    for shown in (head, other):
        for obj in (head, other):
            obj.hide_render = obj is not shown
        channels = _ops(ext, "adapters.template_channels").TemplateChannels(shown)
        channels.set({"EA angry": 0.0})
        base = _render(ext, empty_scene, tmp_path / "base.png")
        channels.set({"EA angry": 1.0})
        painted = _render(ext, empty_scene, tmp_path / "painted.png")
        masks.append(np.abs(painted - base).sum(axis=2) > 40)
    a, b = masks
    iou = (a & b).sum() / (a | b).sum()
    print(f"painted pixels: {a.sum()} (MakeHuman UVs) / {b.sum()} (cylindrical UVs), IoU {iou:.3f}")
    assert a.sum() > 300 and iou > 0.75, (a.sum(), b.sum(), iou)


# -- live and bake --------------------------------------------------------------------------------
def test_live_apply_and_bake_drive_the_template_factors(ext, head, empty_scene):
    from emotional_avatar.animation.defaults import expression_library
    from emotional_avatar.animation.driver import DriveFrame

    rig_ops, drive, tp = _ops(ext, "adapters.rig_setup"), _ops(ext, "adapters.bake_writer"), _ops(ext, "adapters.template_graph")
    rig, basis, offsets, mesh, _ = rig_ops.compute_setup(head, expression_library(), default_handle_vertices())
    rig_ops.write_setup(head, rig, basis, offsets, mesh)
    tp.apply_templates(head, {"angry": builtin_template("kumadori"), "happy": builtin_template("blush")})
    live = drive.LiveAvatar(head)
    assert live.templates
    node = head.data.materials[0].node_tree.nodes["EA Templates"]
    values = {k: 0.0 for k in live.keys}
    values.update({"EA angry": 0.7, "EA happy": 1.3})
    live.apply(DriveFrame(values, None, None, "angry", True))
    bpy.context.view_layer.update()     # the factors go through drivers: Blender's event loop evaluates them
    assert node.inputs["Angry"].default_value == pytest.approx(0.7)
    assert node.inputs["Happy"].default_value == pytest.approx(1.0)        # clipped to a mix factor
    live.restore()
    assert node.inputs["Angry"].default_value == 0.0

    times = np.arange(5) / 24.0
    ramp = np.linspace(0.0, 1.0, 5)
    frames = [dict({k: 0.0 for k in live.keys}, **{"EA angry": float(r), "EA sad": float(1 - r)}) for r in ramp]
    live_handles = np.zeros((5, 100, 3), np.float32)
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (5, 1))
    drive._write_bake(head, live, 1, times, frames, live_handles, quats, bpy.context.scene)
    tree = head.data.materials[0].node_tree
    assert tree.animation_data is not None and tree.animation_data.action is not None
    for k, r in enumerate(ramp):
        empty_scene.frame_set(1 + k)
        assert node.inputs["Angry"].default_value == pytest.approx(r, abs=1e-4)
        assert node.inputs["Sad"].default_value == pytest.approx(1 - r, abs=1e-4)
    tp.remove_templates(head)
    assert tree.animation_data is None or tree.animation_data.action is None or not any(
        True for _ in tp._fcurves(tree.animation_data.action, tree.animation_data))


def test_templates_survive_save_and_reload(ext, head, empty_scene, tmp_path):
    tp = _ops(ext, "adapters.template_graph")
    mat_name = head.data.materials[0].name
    before = snapshot(head.data.materials[0])
    tp.apply_templates(head, {"surprised": builtin_template("eye rings")})
    path = tmp_path / "avatar.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    head = bpy.data.objects["Avatar Head"]
    image = next(i for i in bpy.data.images if i.name.startswith("EA template surprised"))
    assert image.packed_file is not None and image.size[0] > 100
    pixels = np.empty(image.size[0] * image.size[1] * 4, np.float32)
    image.pixels.foreach_get(pixels)
    assert pixels[3::4].max() == 1.0                          # the paint came back from the .blend
    channels = _ops(ext, "adapters.template_channels").TemplateChannels(head)
    channels.set({"EA surprised": 0.4})
    assert bpy.data.materials[mat_name].node_tree.nodes["EA Templates"].inputs["Surprised"].default_value \
        == pytest.approx(0.4)
    channels.set({"EA surprised": 0.0})
    tp.remove_templates(head)
    after = snapshot(bpy.data.materials[mat_name])
    assert after["nodes"] == before["nodes"] and after["links"] == before["links"]


def test_a_mesh_without_set_up_gets_its_handles_by_render_detect_raycast(ext, empty_scene):
    """No rig and not the default avatar: the handles come from a face render (as Avatar Set-up finds them)."""
    from emotional_avatar.avatar import load_default_avatar
    from emotional_avatar.templates import align_template
    from templatedata import reshaped_copy

    meshes, materials, avatar = _ops(ext, "adapters.meshes"), _ops(ext, "adapters.materials"), _ops(ext, "adapters.avatar")
    tp = _ops(ext, "adapters.template_graph")
    polymesh = reshaped_copy(load_default_avatar().head)
    obj = bpy.data.objects.new("Other Head", meshes.mesh_from_polymesh("Other Head", polymesh))
    obj.matrix_world = avatar.CORE_TO_BLENDER
    obj.data.materials.append(materials.make_skin_material())
    empty_scene.collection.objects.link(obj)
    report = tp.apply_templates(obj, {"angry": builtin_template("kumadori")})
    found = report["aligned"]["angry"]
    known = align_template(builtin_template("kumadori"), polymesh, default_handle_vertices())
    assert found.report["points_used"] == 46
    verts = face_vertices(polymesh, default_handle_vertices())
    uv = vertex_uvs(polymesh, verts, handle_uvs(polymesh, default_handle_vertices()))
    uv = uv[~np.isnan(uv[:, 0])]
    a, b = found.sample(uv)[:, 3] > 0.5, known.sample(uv)[:, 3] > 0.5
    iou = (a & b).sum() / (a | b).sum()
    print(f"detected vs known handles: painted-vertex IoU {iou:.3f}")
    assert a.sum() > 50 and iou > 0.5, iou
