"""Foreign heads, made by code from the default avatar: other topologies, sizes, axes and parts.

Every head comes from the default avatar's mesh (the MakeHuman base mesh, CC0) and, for eyes and teeth,
from the same base mesh's helper geometry, so nothing here needs a licence of its own. Each builder
returns a new mesh object, without shape keys, linked into the given collection; its mesh data is in its
own units and axes, and its object transform stands it upright in Blender (face towards -Y), as an
imported file would.

The default avatar's core frame is decimetres, +Y up, face along +Z; "dm" below means that frame.
"""

from __future__ import annotations

import json
import math

import numpy as np
import bpy
import bmesh
from mathutils import Matrix

from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.mesh import PolyMesh, read_obj

#: the order the tests and the benchmark go through them
HEAD_NAMES = ("remeshed", "dense", "reshaped", "slit", "centimetres", "mask")

REMESH_VOXEL_DM = 0.035          # 3.5 mm voxels: ~20k vertices, a closed mouth, no MakeHuman edge left
DECIMATE_RATIO = 0.95            # then Catmull-Clark twice: ~70k vertices
NECK_RECUT_DM = 0.1              # the remeshed neck is cut again this far above the old cut (its cap goes)


def _mesh_from_polymesh(name: str, mesh: PolyMesh) -> bpy.types.Mesh:
    from emotional_avatar.cli.blender_layer import import_blender_module

    return import_blender_module("operators.adapters.meshes").mesh_from_polymesh(name, mesh)


def _polymesh(obj: bpy.types.Object) -> PolyMesh:
    from emotional_avatar.cli.blender_layer import import_blender_module

    return import_blender_module("operators.adapters.meshes").polymesh_from_mesh(obj.data)


def _core_to_blender(avatar, scale_to_metres: float) -> Matrix:
    """The default avatar's object transform for mesh data in units of ``scale_to_metres`` metres."""
    origin = Matrix.Translation((avatar.origin_in_base * 0.1 / scale_to_metres).tolist())
    return Matrix.Rotation(math.pi / 2, 4, 'X') @ Matrix.Scale(scale_to_metres, 4) @ origin


def _new_object(name: str, mesh: PolyMesh, matrix: Matrix, collection, kind: str, unit_m: float):
    obj = bpy.data.objects.new(name, _mesh_from_polymesh(name, mesh))
    obj.matrix_world = matrix
    obj["ea_test_head"] = json.dumps({"kind": kind, "unit_m": unit_m})
    collection.objects.link(obj)
    return obj


def _apply_modifiers(obj: bpy.types.Object) -> None:
    """Bake the object's modifier stack into its mesh data (no operator, no context needed)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    baked = bpy.data.meshes.new_from_object(obj.evaluated_get(depsgraph))
    old = obj.data
    obj.modifiers.clear()
    obj.data = baked
    bpy.data.meshes.remove(old)


def _cut_below(obj: bpy.types.Object, height_dm: float) -> None:
    """Cut the mesh with the plane y = height (core frame) and delete what is below: an open neck."""
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    geom = [*bm.verts, *bm.edges, *bm.faces]
    bmesh.ops.bisect_plane(bm, geom=geom, plane_co=(0, height_dm, 0), plane_no=(0, 1, 0), clear_inner=True)
    bm.to_mesh(obj.data)
    bm.free()


def _keep_largest_piece(obj: bpy.types.Object) -> None:
    """Delete every loose piece but the largest (remeshing and cutting leave crumbs)."""
    from emotional_avatar.avatar.default import largest_component

    mesh = _polymesh(obj)
    keep = largest_component(mesh)
    if keep.all():
        return
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[i] for i in np.flatnonzero(~keep)], context='FACES')
    loose = [v for v in bm.verts if not v.link_faces]
    bmesh.ops.delete(bm, geom=loose, context='VERTS')
    bm.to_mesh(obj.data)
    bm.free()


def _default_object(avatar, name: str, collection, kind: str):
    return _new_object(name, avatar.head, _core_to_blender(avatar, 0.1), collection, kind, 0.1)


def _fill_holes(obj: bpy.types.Object) -> None:
    """Cap every open boundary (the neck): the voxel remesher needs a closed surface to find its inside."""
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bmesh.ops.holes_fill(bm, edges=bm.edges[:], sides=0)
    bm.to_mesh(obj.data)
    bm.free()


def remeshed(avatar, collection):
    """The default head voxel-remeshed: a topology of its own, the mouth closed, the neck cut again."""
    obj = _default_object(avatar, "Foreign remeshed", collection, "remeshed")
    _fill_holes(obj)
    mod = obj.modifiers.new("Remesh", 'REMESH')
    mod.mode, mod.voxel_size, mod.adaptivity = 'VOXEL', REMESH_VOXEL_DM, 0.0
    _apply_modifiers(obj)
    _cut_below(obj, avatar.head.vertices[:, 1].min() + NECK_RECUT_DM)
    _keep_largest_piece(obj)
    return obj


def dense(avatar, collection):
    """The default head decimated (its edge flow gone to triangles), then subdivided twice: ~70k vertices."""
    obj = _default_object(avatar, "Foreign dense", collection, "dense")
    decimate = obj.modifiers.new("Decimate", 'DECIMATE')
    decimate.decimate_type, decimate.ratio = 'COLLAPSE', DECIMATE_RATIO
    subsurf = obj.modifiers.new("Subdivision", 'SUBSURF')
    subsurf.levels = subsurf.render_levels = 2
    _apply_modifiers(obj)
    return obj


def _reshape(v: np.ndarray) -> np.ndarray:
    """Other proportions (core frame, dm): a broader skull, a longer and flatter face, a wider jaw."""
    v = v.copy()
    eyes_y = 1.2                                        # about eye height above the neck pivot, dm
    v[:, 0] *= 1.12
    v[:, 1] = eyes_y + (v[:, 1] - eyes_y) * 1.08
    v[:, 2] *= 0.92
    jaw = np.clip((eyes_y - 0.6 - v[:, 1]) / 0.8, 0.0, 1.0)    # 0 above the cheeks, 1 at the chin
    v[:, 0] *= 1.0 + 0.10 * jaw
    return v


def reshaped(avatar, collection):
    """Other proportions, and stored as most Blender users' meshes are: metres, +Z up, face towards -Y,
    the object transform identity (an OBJ import applies the axis change to the data)."""
    to_world = np.array(_core_to_blender(avatar, 0.1))
    v = _reshape(avatar.head.vertices)
    v = v @ to_world[:3, :3].T + to_world[:3, 3]
    mesh = PolyMesh(v, avatar.head.loop_starts, avatar.head.loop_totals, avatar.head.corner_verts,
                    avatar.head.corner_uvs)
    return _new_object("Foreign reshaped", mesh, Matrix.Identity(4), collection, "reshaped", 1.0)


def _helper_parts(avatar, names: tuple[str, ...]) -> PolyMesh:
    """The base mesh's helper geometry of the given groups (eyes, teeth, tongue), in the head's frame."""
    from emotional_avatar.assets.paths import data_dir

    folder = data_dir() / "makehuman"
    base = read_obj(folder / "base.obj")
    groups = json.loads((folder / "basemesh_vertex_groups.json").read_text())
    member = np.zeros(base.n_vertices, dtype=bool)
    for name in names:
        for a, b in groups[name]:
            member[a:b + 1] = True
    polygons = np.logical_and.reduceat(member[base.corner_verts], base.loop_starts)
    parts, _ = base.submesh(polygons)
    parts.vertices = parts.vertices - avatar.origin_in_base
    return parts


def _join(a: PolyMesh, b: PolyMesh) -> PolyMesh:
    return PolyMesh(np.concatenate([a.vertices, b.vertices]),
                    np.concatenate([a.loop_starts, b.loop_starts + len(a.corner_verts)]),
                    np.concatenate([a.loop_totals, b.loop_totals]),
                    np.concatenate([a.corner_verts, b.corner_verts + a.n_vertices]))


#: the parts a game or scan head usually carries in its one mesh
EYE_AND_TEETH_HELPERS = ("helper-l-eye", "helper-r-eye", "helper-upper-teeth", "helper-lower-teeth", "helper-tongue")


def slit(avatar, collection):
    """No mouth bag: the lips end at an open slit; eyeballs, teeth and tongue are loose parts of the
    same mesh (as in many exported characters, where one object holds the whole head)."""
    keep = np.ones(avatar.head.n_polygons, dtype=bool)
    keep[avatar.mouth_polygons] = False
    skin, _ = avatar.head.submesh(keep)
    skin.corner_uvs = None
    mesh = _join(skin, _helper_parts(avatar, EYE_AND_TEETH_HELPERS))
    return _new_object("Foreign slit", mesh, _core_to_blender(avatar, 0.1), collection, "slit", 0.1)


def centimetres(avatar, collection):
    """The default head in centimetres, +Y up in the mesh data, the object rotated and scaled 0.01 to
    stand upright (an FBX from a Y-up tool imports so)."""
    mesh = PolyMesh(avatar.head.vertices * 10.0, avatar.head.loop_starts, avatar.head.loop_totals,
                    avatar.head.corner_verts, avatar.head.corner_uvs)
    return _new_object("Foreign centimetres", mesh, _core_to_blender(avatar, 0.01), collection, "centimetres", 0.01)


#: the mask: in front of this depth (dm, along the face's +Z) and between these heights (dm)
MASK_FRONT_Z = 0.6
MASK_HEIGHTS = (0.35, 2.2)


def mask(avatar, collection):
    """Only the front of the face: everything behind a plane in front of the ears, under the chin and
    over the brows is cut away, leaving one open boundary all round (the mouth bag stays)."""
    v = avatar.head.vertices
    inside = (v[:, 2] > MASK_FRONT_Z) & (v[:, 1] > MASK_HEIGHTS[0]) & (v[:, 1] < MASK_HEIGHTS[1])
    polygons = np.logical_and.reduceat(inside[avatar.head.corner_verts], avatar.head.loop_starts)
    face, _ = avatar.head.submesh(polygons)
    obj = _new_object("Foreign mask", face, _core_to_blender(avatar, 0.1), collection, "mask", 0.1)
    _keep_largest_piece(obj)
    return obj


COLLAPSED_VERTICES = 6000


def collapsed(avatar, collection):
    """The default head subdivided once, then collapse-decimated to ~6k triangulated vertices (as
    bench/setup_speed.py's "remeshed"): coarse, zigzag lips. Not in HEAD_NAMES: tested on its own."""
    obj = _default_object(avatar, "Foreign collapsed", collection, "collapsed")
    subsurf = obj.modifiers.new("Subdivision", 'SUBSURF')
    subsurf.levels = subsurf.render_levels = 1
    _apply_modifiers(obj)
    decimate = obj.modifiers.new("Decimate", 'DECIMATE')
    decimate.decimate_type, decimate.ratio = 'COLLAPSE', COLLAPSED_VERTICES / len(obj.data.vertices)
    obj.modifiers.new("Triangulate", 'TRIANGULATE').quad_method = 'BEAUTY'
    _apply_modifiers(obj)
    return obj


def default(avatar, collection):
    """The default head itself, bare (no materials, no face units): the reference the others differ from."""
    return _default_object(avatar, "Reference default", collection, "default")


BUILDERS = {"default": default, "remeshed": remeshed, "dense": dense, "reshaped": reshaped, "slit": slit,
            "centimetres": centimetres, "mask": mask, "collapsed": collapsed}


def build_head(name: str, collection=None):
    """Make the foreign head ``name`` (one of HEAD_NAMES, or "default") in ``collection`` (the scene's by default)."""
    collection = collection or bpy.context.scene.collection
    return BUILDERS[name](load_default_avatar(), collection)


def unit_metres(obj: bpy.types.Object) -> float:
    """Metres per mesh unit of a head made here (its object scale; 0.1 for the decimetre heads)."""
    return float(json.loads(obj["ea_test_head"])["unit_m"])
