"""Accessories in Blender: make the default ones, register any mesh on the face, bind it, import MakeHuman assets.

An accessory is a mesh object parented to the face with its binding (JSON) in a custom property
(accessory_binding.py); its shape keys follow the face's (accessory_keys.py).
"""

from __future__ import annotations

import json

import numpy as np
import bpy
from mathutils import Matrix

from ...emotional_avatar.accessories import register_accessory
from ...emotional_avatar.accessories.binding import Binding
from ...emotional_avatar.accessories.default import DEFAULT_ACCESSORIES, brow_landmarks_from_handles
from ...emotional_avatar.assets.paths import data_dir, require_file
from ...emotional_avatar.deform.basis import one_blas_thread
from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.handles.layout import HANDLE_LANDMARKS
from ...emotional_avatar.mesh import PolyMesh, read_obj
from .materials import new_node_material, principled_node, set_input
from .accessory_binding import BINDING_PROP, FIT_PROP, remember_follower
from .meshes import mesh_from_polymesh, polymesh_from_mesh
from .rig import known_handle_vertices

ACCESSORY_NAMES = ("beard", "moustache", "topknot", "eyebrows")
#: what Add Default Accessories makes unless asked: a full beard and moustache hide the mouth (the network
#: read a happy key as happy in 1 of 18 renders with them, issue 14), so they are offered, not defaulted
DEFAULT_ACCESSORY_NAMES = ("topknot", "eyebrows")


def _hair_material(name: str, colour) -> bpy.types.Material:
    mat = new_node_material(name)
    bsdf = principled_node(mat.node_tree)
    bsdf.inputs["Base Color"].default_value = (*colour, 1.0)
    set_input(bsdf, ("Roughness",), 0.55)
    set_input(bsdf, ("Sheen Weight", "Sheen"), 0.4)
    mat.diffuse_color = (*colour, 1.0)
    return mat


def _store(face: bpy.types.Object, name: str, vertices: np.ndarray, mesh: PolyMesh, binding: Binding,
           colour) -> bpy.types.Object:
    fitted = PolyMesh(vertices, mesh.loop_starts, mesh.loop_totals, mesh.corner_verts, mesh.corner_uvs)
    obj = bpy.data.objects.new(name, mesh_from_polymesh(name, fitted))
    obj.data.materials.append(_hair_material(f"{name} Hair", colour))
    obj.parent = face
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj[BINDING_PROP] = json.dumps(binding.to_dict())
    for collection in face.users_collection:
        collection.objects.link(obj)
    return obj


def default_accessory_options(face: bpy.types.Object, face_mesh: PolyMesh) -> dict[str, dict]:
    """Keyword arguments for the default accessories that the face's Blender data can tell.

    The eyebrows go on the FaceMesh brow landmarks when the face's handles are known (a set-up
    avatar, or the default one): where a tracker looks for brows. Other faces get them above the
    eye sockets the core finds in the mesh.
    """
    handles = known_handle_vertices(face)
    if handles is None:
        return {}
    return {"eyebrows": {"brow_landmarks": brow_landmarks_from_handles(face_mesh.vertices, handles)}}


PARALLEL_ACCESSORIES = 2           # workers making default accessories (this machine's and most laptops' cores)


def _make_default_accessory(name: str, face_mesh: PolyMesh, options: dict):
    """One default accessory made for ``face_mesh`` and registered on it: (accessory, registration). Pure."""
    accessory = DEFAULT_ACCESSORIES[name](face_mesh, **options)
    reg = register_accessory(face_mesh, accessory.mesh, st=(accessory.st_accessory, accessory.st_face),
                             ld=accessory.ld, ks=accessory.ks, kb=accessory.kb)
    return accessory, reg


def add_default_accessories(face: bpy.types.Object, names=DEFAULT_ACCESSORY_NAMES,
                            progress=lambda done: None) -> list[bpy.types.Object]:
    """Make the default beard / moustache / topknot / eyebrows for ``face``, register and bind them.

    ``progress(done)`` is called after each accessory's registration (for the window manager's bar).
    """
    from concurrent.futures import ThreadPoolExecutor

    face_mesh = polymesh_from_mesh(face.data)
    options = default_accessory_options(face, face_mesh)
    made = []
    # compute everything first (a failure adds nothing), the accessories side by side: their sparse
    # factorisations and solves release the GIL, and BLAS on one thread each keeps two from fighting
    with one_blas_thread(), ThreadPoolExecutor(max_workers=PARALLEL_ACCESSORIES) as pool:
        jobs = [pool.submit(_make_default_accessory, name, face_mesh, options.get(name, {})) for name in names]
        for job in jobs:
            made.append(job.result())
            progress(len(made))
    stored = [_store(face, f"{face.name} {a.name.title()}", reg.vertices, a.mesh, reg.binding, a.colour)
              for a, reg in made]
    for obj, (_, reg) in zip(stored, made):
        remember_follower(obj, reg)
    return stored


def _in_face_frame(face: bpy.types.Object, obj: bpy.types.Object) -> PolyMesh:
    """``obj``'s mesh with its vertices in ``face``'s local frame (where the face's mesh data lives)."""
    acc = polymesh_from_mesh(obj.data)
    to_face = np.array(face.matrix_world.inverted() @ obj.matrix_world)
    return PolyMesh(acc.vertices @ to_face[:3, :3].T + to_face[:3, 3], acc.loop_starts, acc.loop_totals,
                    acc.corner_verts, acc.corner_uvs)


def check_converged(report: dict, accept_unconverged: bool) -> None:
    """Raise AvatarError for a fit without ST points that did not converge (unless the user accepts it)."""
    if report.get("converged") is False and not accept_unconverged:
        raise AvatarError("the fit from the current placement did not converge; nothing changed. Move the "
                          "accessory closer to its place, or tick 'Accept Unconverged'")


def face_landmarks(face: bpy.types.Object, face_mesh: PolyMesh) -> dict:
    """The face's FaceMesh landmarks ``{id: (3,)}`` from its known handles (set-up rig or default avatar), or {}."""
    handles = known_handle_vertices(face)
    if handles is None or len(handles) != len(HANDLE_LANDMARKS):
        return {}
    return {int(i): face_mesh.vertices[v] for i, v in zip(HANDLE_LANDMARKS, handles)}


def register_existing(face: bpy.types.Object, obj: bpy.types.Object, rule: str = "triangle", motion: str = "auto",
                      accept_unconverged: bool = False) -> dict:
    """Register a user's accessory object on ``face`` from its current placement (contact fit + LD points).

    Everything is computed before anything is written: a failure leaves the scene as it was.
    """
    if obj.type != 'MESH' or obj is face:
        raise AvatarError("pick a mesh object other than the face as the accessory")
    face_mesh = polymesh_from_mesh(face.data)
    reg = register_accessory(face_mesh, _in_face_frame(face, obj), rule=rule, name=obj.name, motion=motion,
                             landmarks=face_landmarks(face, face_mesh))
    check_converged(reg.report, accept_unconverged)
    write_registration(face, obj, reg)
    return reg.report


def write_registration(face: bpy.types.Object, obj: bpy.types.Object, reg) -> None:
    """Put a registered accessory's fitted vertices, binding and fit report on ``obj``, parented to ``face``."""
    obj.parent = face
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj.matrix_basis = Matrix.Identity(4)                     # its vertices are now in the face's frame
    if obj.data.shape_keys is not None:                       # stale keys of an earlier binding
        obj.shape_key_clear()
    obj.data.vertices.foreach_set("co", reg.vertices.astype(np.float32).ravel())
    obj.data.update()
    obj[BINDING_PROP] = json.dumps(reg.binding.to_dict())
    obj[FIT_PROP] = json.dumps({k: v for k, v in reg.report.items() if isinstance(v, (bool, int, float, str))})


def fit_report(obj: bpy.types.Object) -> dict | None:
    """The stored fit report of an accessory (None when absent or unreadable): for the panel."""
    try:
        doc = json.loads(obj.get(FIT_PROP, ""))
    except (TypeError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def motion_of(obj: bpy.types.Object) -> str:
    """``"rigid"`` or ``"deform"``: how a bound accessory follows the face (from its binding)."""
    try:
        return json.loads(obj.get(BINDING_PROP, "{}")).get("motion", "deform")
    except (TypeError, ValueError, AttributeError):
        return "deform"


def rebind(face: bpy.types.Object, obj: bpy.types.Object, motion: str) -> dict:
    """Bind an accessory again where it is, deforming or rigid (its shape stays as it is now)."""
    if BINDING_PROP not in obj:
        raise AvatarError(f"'{obj.name}' is not a bound accessory")
    binding = Binding.from_json(obj[BINDING_PROP])
    reg = register_accessory(polymesh_from_mesh(face.data), _in_face_frame(face, obj), rule=binding.rule,
                             refine=False, ks=binding.ks, kb=binding.kb, name=obj.name, motion=motion)
    write_registration(face, obj, reg)
    return reg.report


def import_makehuman_asset(face: bpy.types.Object, path: str, motion: str = "auto",
                           accept_unconverged: bool = False) -> tuple[bpy.types.Object, dict]:
    """Add a MakeHuman asset (.mhclo + .obj, + .mhmat) to ``face``: exactly by its .mhclo on a MakeHuman-topology
    face (the default avatar's included), registered on any other; then bound like any accessory."""
    from ...emotional_avatar.accessories.makehuman import fit_asset, makehuman_index, read_asset

    asset = read_asset(path)
    base_path = require_file(data_dir() / "makehuman" / "base.obj", "MakeHuman base mesh")
    face_mesh = polymesh_from_mesh(face.data)
    index = makehuman_index(face_mesh, base_path, data_dir() / "avatar" / "default_head.npz")
    reg = fit_asset(face_mesh, asset, read_obj(base_path), index, motion=motion)
    check_converged(reg.report, accept_unconverged)
    obj = _store(face, f"{face.name} {asset.name}", reg.vertices, asset.mesh, reg.binding, asset.colour())
    obj[FIT_PROP] = json.dumps({k: v for k, v in reg.report.items() if isinstance(v, (bool, int, float, str))})
    return obj, reg.report
