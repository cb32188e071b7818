"""Core arrays -> Blender meshes, through the bulk ``foreach_set`` paths (no per-vertex loops)."""

from __future__ import annotations

import numpy as np
import bpy
from ...emotional_avatar.mesh import PolyMesh


def mesh_from_polymesh(name: str, polymesh) -> bpy.types.Mesh:
    """A new Blender mesh with the PolyMesh's vertices, polygons and (if any) UVs."""
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(polymesh.n_vertices)
    mesh.vertices.foreach_set("co", polymesh.vertices.astype(np.float32).ravel())
    mesh.loops.add(len(polymesh.corner_verts))
    mesh.loops.foreach_set("vertex_index", polymesh.corner_verts.astype(np.int32))
    mesh.polygons.add(polymesh.n_polygons)
    mesh.polygons.foreach_set("loop_start", polymesh.loop_starts.astype(np.int32))
    if polymesh.corner_uvs is not None:
        layer = mesh.uv_layers.new(name="UVMap")
        layer.data.foreach_set("uv", polymesh.corner_uvs.astype(np.float32).ravel())
    mesh.update(calc_edges=True)
    mesh.validate(clean_customdata=False)
    mesh.polygons.foreach_set("use_smooth", np.ones(polymesh.n_polygons, dtype=bool))
    return mesh


def add_shape_keys(obj: bpy.types.Object, offsets: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
    """Add a Basis key (if missing) and one key per entry ``name -> (vertex idx, offsets)``."""
    if obj.data.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
    count = len(obj.data.vertices)
    rest = np.empty(count * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", rest)
    rest = rest.reshape(-1, 3)
    for name, (idx, delta) in offsets.items():
        key = obj.shape_key_add(name=name, from_mix=False)
        co = rest.copy()
        co[idx] += delta.astype(np.float32)
        key.points.foreach_set("co", co.ravel())
        key.slider_min, key.slider_max = 0.0, 1.0
        key.value = 0.0                          # Blender 5.x starts new keys at 1.0


def polymesh_from_mesh(mesh: bpy.types.Mesh):
    """The mesh's rest shape (its vertex positions, not shape keys or modifiers) as a core PolyMesh."""
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
    mesh.vertices.foreach_get("co", co)
    starts = np.empty(len(mesh.polygons), dtype=np.int64)
    totals = np.empty(len(mesh.polygons), dtype=np.int64)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    corners = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", corners)
    uvs = None
    if mesh.uv_layers.active is not None:
        uvs = np.empty(len(mesh.loops) * 2, dtype=np.float64)
        mesh.uv_layers.active.data.foreach_get("uv", uvs)
        uvs = uvs.reshape(-1, 2)
    return PolyMesh(co.reshape(-1, 3), starts, totals, corners, uvs)
