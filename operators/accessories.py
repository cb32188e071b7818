"""Accessories in Blender: register them on the face, store their binding, give them the face's keys.

An accessory is a mesh object parented to the face with its binding (JSON) in a custom property.
Everything after the handles is linear, so every face shape key has an exact accessory shape key
``B_acc S (face key)``; per frame the live key goes through the composed map ``B_acc S B``.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import bpy
from mathutils import Matrix

from ..emotional_avatar.accessories import AccessoryFollower, register_accessory
from ..emotional_avatar.accessories.binding import Binding
from ..emotional_avatar.accessories.rigid import RigidFollower
from ..emotional_avatar.errors import AvatarError
from ..emotional_avatar.mesh import PolyMesh
from .caches import DataCache
from .meshes import mesh_from_polymesh, polymesh_from_mesh

BINDING_PROP = "emotional_avatar_binding"
FIT_PROP = "emotional_avatar_fit"          # JSON: the last registration's report (gap, penetration, convergence)
ACCESSORY_NAMES = ("beard", "moustache", "topknot", "eyebrows")
#: what Add Default Accessories makes unless asked: a full beard and moustache hide the mouth (the network
#: read a happy key as happy in 1 of 18 renders with them, issue 14), so they are offered, not defaulted
DEFAULT_ACCESSORY_NAMES = ("topknot", "eyebrows")


def accessories_of(face: bpy.types.Object) -> list[bpy.types.Object]:
    """Registered accessories of ``face`` (children carrying a binding)."""
    return [c for c in face.children if c.type == 'MESH' and BINDING_PROP in c]


def _hair_material(name: str, colour) -> bpy.types.Material:
    from .materials import new_node_material, principled_node, set_input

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
    from ..emotional_avatar.accessories.default import brow_landmarks_from_handles
    from .rig import known_handle_vertices

    handles = known_handle_vertices(face)
    if handles is None:
        return {}
    return {"eyebrows": {"brow_landmarks": brow_landmarks_from_handles(face_mesh.vertices, handles)}}


PARALLEL_ACCESSORIES = 2           # workers making default accessories (this machine's and most laptops' cores)


def _make_default_accessory(name: str, face_mesh: PolyMesh, options: dict):
    """One default accessory made for ``face_mesh`` and registered on it: (accessory, registration). Pure."""
    from ..emotional_avatar.accessories.default import DEFAULT_ACCESSORIES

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

    from ..emotional_avatar.deform.basis import one_blas_thread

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


def remember_follower(obj: bpy.types.Object, registration) -> None:
    """Cache the follower from the registration's own basis: fitting it again from the binding costs as
    much as the registration did (half of Add Default Accessories)."""
    key, binding, _ = _follower_inputs(obj)
    basis = getattr(registration, "basis", None)
    if binding.motion != "rigid" and basis is not None and np.array_equal(binding.accessory_vertices, basis.handles_):
        _follower_cache.put(key, AccessoryFollower(binding, registration.basis))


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
    from ..emotional_avatar.handles.layout import HANDLE_LANDMARKS
    from .rig import known_handle_vertices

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


_follower_cache = DataCache("accessory followers", 16)    # (binding digest, fingerprint) -> follower


def _follower_inputs(obj: bpy.types.Object):
    """(cache key, binding, fitted mesh) read from ``obj``: everything the follower fit needs."""
    from ..emotional_avatar.animation.rig import fingerprint

    text = obj.get(BINDING_PROP)
    if not isinstance(text, str):
        raise AvatarError(f"'{obj.name}' has no binding: register it again")
    try:
        binding = Binding.from_json(text)             # bounded like a file: no deep nesting, no huge arrays
    except (AvatarError, KeyError, TypeError, ValueError) as exc:
        raise AvatarError(f"'{obj.name}' has no valid binding ({exc}): register it again") from None
    mesh = polymesh_from_mesh(obj.data)
    return (hashlib.sha256(text.encode()).hexdigest()[:32], fingerprint(mesh)), binding, mesh


def _make_follower(binding: Binding, mesh: PolyMesh):
    """A rigid prop's follower or a deforming accessory's, by the binding's motion."""
    if binding.motion == "rigid":
        return RigidFollower.from_binding(binding, mesh)
    return AccessoryFollower.from_binding(binding, mesh)


def follower_for(obj: bpy.types.Object):
    """The follower of a registered accessory (its basis is recomputed from the stored binding once,
    then cached while the binding and the mesh stay the same)."""
    key, binding, mesh = _follower_inputs(obj)
    if key not in _follower_cache:
        _follower_cache.put(key, _make_follower(binding, mesh))
    return _follower_cache.get(key)


def follower_job(obj: bpy.types.Object):
    """A pure callable fitting and caching ``obj``'s follower (for a worker), or None when cached."""
    key, binding, mesh = _follower_inputs(obj)
    if key in _follower_cache:
        return None

    def fit():
        _follower_cache.setdefault(key, _make_follower(binding, mesh))
    return fit


def accessory_keys(obj: bpy.types.Object, follower: AccessoryFollower, face_offsets: dict) -> dict:
    """``{name: (n_acc, 3) key positions}``, the accessory counterpart ``follow(offset)`` of each face key."""
    rest = polymesh_from_mesh(obj.data).vertices.astype(np.float32)
    names = list(face_offsets)
    if not names:
        return {}
    followed = follower.shape_keys(np.stack([face_offsets[n] for n in names]))
    return {name: rest + offset for name, offset in zip(names, followed)}


def plan_accessory_keys(face: bpy.types.Object, face_offsets: dict) -> list[tuple[bpy.types.Object, dict]]:
    """The keys of every registered accessory of ``face`` for these face keys, computed and not written
    (a damaged binding raises here, before anything changed)."""
    return [(obj, accessory_keys(obj, follower_for(obj), face_offsets)) for obj in accessories_of(face)]


def write_planned_keys(obj: bpy.types.Object, planned: dict) -> None:
    """Write ``planned`` (from ``accessory_keys``) into ``obj``'s shape keys; its other keys stay."""
    if obj.data.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
    keys = obj.data.shape_keys.key_blocks
    for name, co in planned.items():
        key = keys.get(name) or obj.shape_key_add(name=name, from_mix=False)
        key.points.foreach_set("co", co.ravel())
        key.slider_min, key.slider_max, key.value = -10.0, 10.0, 0.0
    obj.data.update()


class LiveAccessory:
    """Per-frame state of one accessory: its keys, rest shape and composed live map ``B_acc S B``."""

    def __init__(self, obj: bpy.types.Object, face_basis, key_names):
        follower = follower_for(obj)
        self.obj = obj
        # a rigid prop: the contact points' map S B (k, 100), then a rigid fit per frame; else B_acc S B (n_acc, 100)
        self.rigid = follower if isinstance(follower, RigidFollower) else None
        self.composed = follower.contact_map(face_basis) if self.rigid else follower.composed(face_basis)
        self.rest = polymesh_from_mesh(obj.data).vertices.astype(np.float32)
        self._live = np.empty_like(self.rest)
        keys = obj.data.shape_keys.key_blocks if obj.data.shape_keys else {}
        missing = [k for k in key_names if k not in keys]
        if missing:
            raise AvatarError(f"accessory '{obj.name}' lacks the keys {missing}: run Avatar Set-up again")
        self.keys = {name: keys[name] for name in key_names}
        from .drive import KeyValues

        self.values = KeyValues(keys, self.keys)

    def apply(self, values: dict, live_handles, live_key: str) -> None:
        self.values.write(values)
        if live_handles is not None and self.rigid is not None:
            np.add(self.rest, self.rigid.pose(self.composed @ live_handles), out=self._live)
            self.keys[live_key].points.foreach_set("co", self._live.ravel())
        elif live_handles is not None:
            np.add(self.rest, self.composed @ live_handles, out=self._live)
            self.keys[live_key].points.foreach_set("co", self._live.ravel())
        self.obj.data.update_tag()


def import_makehuman_asset(face: bpy.types.Object, path: str, motion: str = "auto",
                           accept_unconverged: bool = False) -> tuple[bpy.types.Object, dict]:
    """Add a MakeHuman asset (.mhclo + .obj, + .mhmat) to ``face``: exactly by its .mhclo on a MakeHuman-topology
    face (the default avatar's included), registered on any other; then bound like any accessory."""
    from ..emotional_avatar.accessories.makehuman import fit_asset, makehuman_index, read_asset
    from ..emotional_avatar.assets.paths import data_dir, require_file
    from ..emotional_avatar.mesh import read_obj

    asset = read_asset(path)
    base_path = require_file(data_dir() / "makehuman" / "base.obj", "MakeHuman base mesh")
    face_mesh = polymesh_from_mesh(face.data)
    index = makehuman_index(face_mesh, base_path, data_dir() / "avatar" / "default_head.npz")
    reg = fit_asset(face_mesh, asset, read_obj(base_path), index, motion=motion)
    check_converged(reg.report, accept_unconverged)
    obj = _store(face, f"{face.name} {asset.name}", reg.vertices, asset.mesh, reg.binding, asset.colour())
    obj[FIT_PROP] = json.dumps({k: v for k, v in reg.report.items() if isinstance(v, (bool, int, float, str))})
    return obj, reg.report
