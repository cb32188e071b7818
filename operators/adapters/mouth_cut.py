"""Avatar Set-up's closed-mouth step: cut the lips of the user's mesh apart and add a dark mouth bag.

The plan is the core's (``emotional_avatar.mesh.closed_mouth``); here it is written with bmesh so the
mesh keeps everything it had: each copy of a lip vertex is made from its original (position in every
shape key, vertex-group weights, other attributes), each polygon below the lips is rebuilt from the old
one (material, smoothing, every UV layer and corner attribute), and the bag's vertices sit at their rest
position in every shape key. The bag takes the "Avatar Mouth" material (the default avatar's mouth inside).

``cut_closed_mouth`` returns a snapshot to ``restore`` the mesh from when a later step of set-up fails.
"""

from __future__ import annotations

import json

import numpy as np
import bmesh
import bpy

from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.handles import HANDLE_LANDMARKS
from ...emotional_avatar.mesh.closed_mouth import handles_on_cut_mouth, is_closed_mouth, open_closed_mouth
from .materials import MOUTH_MATERIAL, make_mouth_material
from .meshes import polymesh_from_mesh

MOUTH_CUT_PROP = "emotional_avatar_mouth_cut"     # JSON: what the cut added (set-up cuts a mouth once)


def plan_cut(obj: bpy.types.Object, placement):
    """The core's MouthCut for ``obj``'s closed mouth, or None when its mouth is open (or was cut before)."""
    if MOUTH_CUT_PROP in obj or placement.corrections.get("mouth_opening"):
        return None
    mesh = polymesh_from_mesh(obj.data)
    if not is_closed_mouth(mesh, dict(zip(HANDLE_LANDMARKS.tolist(), placement.vertices.tolist()))):
        return None
    return open_closed_mouth(mesh, placement.vertices, HANDLE_LANDMARKS)


def _mouth_slot(obj: bpy.types.Object) -> int:
    """The material slot of the mouth's inside on ``obj`` (added, after an empty slot for a mesh with none)."""
    mesh = obj.data
    for k, mat in enumerate(mesh.materials):
        if mat is not None and mat.name.startswith(MOUTH_MATERIAL):
            return k
    if len(mesh.materials) == 0:
        mesh.materials.append(None)                 # the skin keeps slot 0 (its default look)
    mat = bpy.data.materials.get(MOUTH_MATERIAL) or make_mouth_material()
    mesh.materials.append(mat)
    return len(mesh.materials) - 1


def cut_closed_mouth(obj: bpy.types.Object, cut) -> tuple[bmesh.types.BMesh, int]:
    """Write ``cut`` (a core MouthCut of ``obj``'s mesh) into ``obj``; returns the mesh as it was (a
    BMesh, and its number of material slots) for ``restore``. The written mesh is checked against the
    plan's vertex positions; on any failure the mesh is left as it was."""
    mesh = obj.data
    before = bmesh.new()
    before.from_mesh(mesh)
    slots = len(mesh.materials)
    bm = bmesh.new()
    try:
        bm.from_mesh(mesh)
        bm.verts.ensure_lookup_table()
        bm.faces.ensure_lookup_table()
        if len(bm.verts) != cut.n_old:
            raise AvatarError("the mesh changed while its mouth was being cut")
        plan = cut.mesh
        shapes = list(bm.verts.layers.shape.values())
        verts = list(bm.verts)
        old_faces = [bm.faces[int(p)] for p in cut.lower_polygons]
        copy_of = {}
        for v in cut.line[1:-1]:
            copy_of[int(v)] = bm.verts.new(verts[int(v)].co, verts[int(v)])   # every layer from the original
        for face, p in zip(old_faces, cut.lower_polygons):
            start, total = plan.loop_starts[p], plan.loop_totals[p]
            wanted = plan.corner_verts[start:start + total]
            loops = list(face.loops)
            if [l.vert.index for l in loops] != [int(v) if v < cut.n_old else int(cut.line[1:-1][v - cut.n_old])
                                                 for v in wanted]:
                raise AvatarError("the mesh's polygons are not the ones the cut was planned on")
            corners = [copy_of.get(l.vert.index, l.vert) if w >= cut.n_old else l.vert
                     for l, w in zip(loops, wanted)]
            new = bm.faces.new(corners, face)
            for nl, ol in zip(new.loops, loops):
                nl.copy_from(ol)                            # UVs and corner attributes
        bmesh.ops.delete(bm, geom=old_faces, context='FACES_ONLY')
        wire = [e for e in bm.edges if not e.link_faces]
        bmesh.ops.delete(bm, geom=wire, context='EDGES')
        bm.verts.index_update()

        slot = _mouth_slot(obj)
        bag = []
        for i in cut.bag_vertices:
            v = bm.verts.new(plan.vertices[i])
            for layer in shapes:
                v[layer] = v.co
            bag.append(v)
        bm.verts.index_update()
        verts = list(bm.verts)
        uv_layers = list(bm.loops.layers.uv.values())
        for p in cut.bag_polygons:
            start, total = plan.loop_starts[p], plan.loop_totals[p]
            face = bm.faces.new([verts[int(v)] for v in plan.corner_verts[start:start + total]])
            face.material_index, face.smooth = slot, True
            if plan.corner_uvs is not None:
                for layer in uv_layers:
                    for loop, uv in zip(face.loops, plan.corner_uvs[start:start + total]):
                        loop[layer].uv = uv
        bm.verts.index_update()
        written = np.array([v.co for v in bm.verts])
        if written.shape != plan.vertices.shape or np.abs(written - plan.vertices).max() > 1e-4:
            raise AvatarError("the cut mesh does not match its plan")
        bm.to_mesh(mesh)
        mesh.update()
    except Exception:
        before.to_mesh(mesh)
        while len(mesh.materials) > slots:
            mesh.materials.pop()
        before.free()
        raise
    finally:
        bm.free()
    obj[MOUTH_CUT_PROP] = json.dumps({
        "lip_line": cut.line.tolist(), "lower_edge": cut.lower_copy.tolist(), "added_vertices": cut.added,
        "bag_vertices": len(cut.bag_vertices), "bag_scale": round(cut.scale, 3),
        "followers": [[*map(int, f), float(w)] for f, w in zip(cut.followers, cut.follower_weights)]})
    return before, slots


def restore(obj: bpy.types.Object, before: bmesh.types.BMesh, slots: int) -> None:
    """Put ``obj``'s mesh back as it was before ``cut_closed_mouth`` (its snapshot and material slots)."""
    mesh = obj.data
    before.to_mesh(mesh)
    before.free()
    while len(mesh.materials) > slots:
        mesh.materials.pop()
    if MOUTH_CUT_PROP in obj:
        del obj[MOUTH_CUT_PROP]
    mesh.update()


def mouth_bag(obj: bpy.types.Object, n_vertices: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(followers (k, 3), weights (k,), the lips' and bag's vertices) of the mouth Avatar Set-up cut on
    ``obj``, or None (never cut, or the mesh no longer has the vertices)."""
    text = obj.get(MOUTH_CUT_PROP)
    if not text:
        return None
    try:
        doc = json.loads(text)
        rows = np.asarray(doc["followers"], dtype=np.float64).reshape(-1, 4)
        lips = np.asarray([*doc["lip_line"], *doc["lower_edge"]], dtype=np.int64)
    except (TypeError, ValueError, KeyError):
        return None
    followers = rows[:, :3].astype(np.int64)
    if len(followers) == 0 or followers.max() >= n_vertices or lips.max(initial=0) >= n_vertices:
        return None
    return followers, rows[:, 3], np.union1d(lips, followers[:, 0])


def handles_on_mouth_cut(obj: bpy.types.Object, mesh, handles: np.ndarray) -> np.ndarray:
    """``handles`` moved each onto its own lip of the mouth set-up cut on ``obj`` (see the core's
    ``handles_on_cut_mouth``); unchanged when ``obj`` has no cut."""
    doc = json.loads(obj[MOUTH_CUT_PROP])
    bag = np.array([f[0] for f in doc["followers"]], dtype=np.int64)
    return handles_on_cut_mouth(mesh.vertices, handles, HANDLE_LANDMARKS, np.array(doc["lip_line"]),
                                np.array(doc["lower_edge"]), bag)
