"""Close-up renders of accessories on the default avatar and on a foreign head, through the operators.

    .venv/blender45/bin/python bench/accessory_renders.py [--out build/accessory_renders]

Default avatar: short02 and eyebrow001 through Import MakeHuman Asset (.mhclo, exact), a code-built pair of
glasses registered rigidly with Register Selected. Foreign head (bench/accessory_registration.py: reshaped, in
centimetres, every triangle split): the eyebrows and short02 dropped at a rough placement (4 deg, 3 %, 2 %) and
brought on by Register Selected, the glasses likewise. Workbench renders, front and three-quarter, at rest and
with jawOpen + mouthSmile (the accessories' keys follow). Prints each accessory's fit report.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
ACCESSORIES = ROOT.parent / "shared" / "data" / "meshes" / "makehuman" / "accessories"


def _bench():
    path = ROOT / "bench" / "accessory_registration.py"
    spec = importlib.util.spec_from_file_location("accessory_registration", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _select(accessory, face):
    import bpy

    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    accessory.select_set(True)
    face.select_set(True)
    bpy.context.view_layer.objects.active = face


def _object(name, polymesh, matrix, colour):
    import bpy
    from emotional_avatar_extension.operators.adapters.meshes import mesh_from_polymesh

    obj = bpy.data.objects.new(name, mesh_from_polymesh(name, polymesh))
    obj.matrix_world = matrix
    material = bpy.data.materials.new(name)
    material.diffuse_color = (*colour, 1.0)
    obj.data.materials.append(material)
    bpy.context.collection.objects.link(obj)
    return obj


def _register(obj, face, motion="auto"):
    import bpy

    _select(obj, face)
    result = bpy.ops.avatar.register_accessory('EXEC_DEFAULT', motion=motion)
    print(f"  {obj.name}: {result} {json.loads(obj['emotional_avatar_fit'])}")


def default_scene(bench):
    """The default avatar with imported hair and brows and rigid glasses."""
    import bpy
    from emotional_avatar.avatar.default import load_default_avatar
    from emotional_avatar_extension.operators.adapters.meshes import polymesh_from_mesh

    bpy.ops.avatar.add_default_avatar('EXEC_DEFAULT')
    head = bpy.context.active_object
    for name in ("short02", "eyebrow001"):
        _select(head, head)
        bpy.ops.avatar.import_makehuman_asset('EXEC_DEFAULT', filepath=str(ACCESSORIES / name / f"{name}.mhclo"))
        print(f"  {name}: {json.loads(bpy.data.objects[f'{head.name} {name}']['emotional_avatar_fit'])}")
    glasses = _object("Glasses", bench.glasses(polymesh_from_mesh(head.data), load_default_avatar().eye_centres),
                      head.matrix_world.copy(), (0.05, 0.05, 0.06))
    _register(glasses, head, "rigid")
    return head


def foreign_scene(bench):
    """The foreign head (cm) with the brows, short02 and glasses registered from rough placements."""
    import bpy
    from mathutils import Matrix
    from emotional_avatar.accessories.makehuman import read_asset
    from emotional_avatar.mesh import PolyMesh

    face_mesh, positions = bench.heads()["foreign"]
    matrix = Matrix.Translation((0.0, 0.0, -0.45)) @ Matrix.Rotation(math.pi / 2, 4, 'X') @ Matrix.Scale(0.01, 4)
    face = _object("Foreign Head", face_mesh, matrix, (0.8, 0.62, 0.52))
    _carry_face_units(bench, face, ("jawOpen", "mouthSmileLeft", "mouthSmileRight", "browInnerUp"))
    height = float(np.ptp(face_mesh.vertices[:, 1]))
    rng = np.random.default_rng(11)
    colours = {"eyebrow001": (0.05, 0.03, 0.02), "short02": (0.25, 0.12, 0.05)}
    for name in ("short02", "eyebrow001"):
        asset = read_asset(ACCESSORIES / name / f"{name}.mhclo")
        truth = asset.fit.apply(positions)
        start = bench.perturbation(rng, truth.mean(axis=0), height).apply(truth)
        mesh = PolyMesh(start, asset.mesh.loop_starts, asset.mesh.loop_totals, asset.mesh.corner_verts)
        obj = _object(name, mesh, matrix, colours[name])
        _register(obj, face, "deform")
        local = np.array([v.co for v in obj.data.vertices], dtype=np.float64)
        err = np.linalg.norm(local - truth, axis=1) / height * 100
        print(f"    {name} vs its .mhclo placement on this head: mean {err.mean():.2f}% worst {err.max():.2f}%")
    eyes = bench.warp(__import__("emotional_avatar.avatar.default", fromlist=["x"]).load_default_avatar().eye_centres)
    glasses = _object("Glasses", bench.glasses(face_mesh, eyes), matrix, (0.05, 0.05, 0.06))
    _register(glasses, face, "rigid")
    return face


def _carry_face_units(bench, face, names) -> None:
    """Shape keys on the foreign head: the default avatar's face units carried through its warp."""
    from emotional_avatar.avatar.default import load_default_avatar
    from emotional_avatar.deform import mesh_triangles
    from emotional_avatar_extension.operators.adapters.meshes import add_shape_keys

    avatar = load_default_avatar()
    V, F = avatar.head.vertices, mesh_triangles(avatar.head)
    edges = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    offsets = {}
    for name in names:
        moved = bench.warp(V + avatar.face_unit_dense(name)) - bench.warp(V)
        dense = np.concatenate([moved, 0.5 * (moved[edges[:, 0]] + moved[edges[:, 1]])])
        offsets[name] = (np.arange(len(dense)), dense)
    add_shape_keys(face, offsets)


def pose(face, values: dict) -> None:
    """Set face keys and the same keys on its accessories."""
    for obj in [face, *face.children]:
        keys = obj.data.shape_keys if obj.type == 'MESH' else None
        if keys is None:
            continue
        for name, value in values.items():
            if name in keys.key_blocks:
                keys.key_blocks[name].value = value


def render(face, out: Path, tag: str) -> list[Path]:
    """Front and three-quarter close-ups of ``face`` (Workbench, material colours)."""
    import bpy
    from mathutils import Vector

    scene = bpy.context.scene
    scene.render.engine = 'BLENDER_WORKBENCH'
    scene.display.shading.color_type = 'MATERIAL'
    scene.display.shading.light = 'STUDIO'
    scene.render.resolution_x = scene.render.resolution_y = 700
    corners = [face.matrix_world @ Vector(c) for c in face.bound_box]
    centre = sum(corners, Vector()) / 8
    target = bpy.data.objects.new("Target", None)
    target.location = centre + Vector((0.0, 0.0, 0.04))
    scene.collection.objects.link(target)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.data.lens = 85
    scene.collection.objects.link(camera)
    scene.camera = camera
    track = camera.constraints.new('TRACK_TO')
    track.target, track.track_axis, track.up_axis = target, 'TRACK_NEGATIVE_Z', 'UP_Y'
    paths = []
    for view, offset in (("front", (0.0, -1.1, 0.08)), ("three_quarter", (0.75, -0.8, 0.12))):
        camera.location = target.location + Vector(offset)
        scene.render.filepath = str(out / f"{tag}_{view}.png")
        bpy.ops.render.render(write_still=True)
        paths.append(Path(scene.render.filepath))
    bpy.data.objects.remove(camera)
    bpy.data.objects.remove(target)
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "accessory_renders")
    args = parser.parse_args()
    import bpy
    from emotional_avatar.cli.blender_layer import register_extension

    register_extension()
    bench = _bench()
    args.out.mkdir(parents=True, exist_ok=True)
    for tag, make in (("default", default_scene), ("foreign", foreign_scene)):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        print(tag)
        face = make(bench)
        for obj in face.children:
            obj.select_set(False)
        written = render(face, args.out, f"{tag}_rest")
        pose(face, {"jawOpen": 0.8, "mouthSmileLeft": 1.0, "mouthSmileRight": 1.0, "browInnerUp": 1.0})
        written += render(face, args.out, f"{tag}_posed")
        print("  wrote " + ", ".join(p.name for p in written))


if __name__ == "__main__":
    main()
