"""Avatar Set-up in Blender: handles, fixed region, basis, expression shape keys, stored on the object.

All computation happens before the first write to Blender data, so a failure leaves the object as it was.
The stored rig is read back through rig.py.
"""

from __future__ import annotations

import json

import numpy as np
import bpy

from ...emotional_avatar.animation.fold_free import fit_fold_free
from ...emotional_avatar.animation.patterns import LIVE_KEY, avatar_patterns
from ...emotional_avatar.animation.rig import AvatarRig
from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.handles.fixed import auto_fixed
from .accessory_keys import plan_accessory_keys, write_planned_keys
from .handles import place_avatar_handles
from .head_turn import write_head_turn
from .meshes import polymesh_from_mesh
from .mouth_cut import handles_on_mouth_cut, mouth_bag
from .rig import FIXED_GROUP, KEYS_PROP, RIG_PROP, group_vertices, remember_basis


def _auto_fixed(mesh, handles: np.ndarray) -> np.ndarray:
    """Far from every handle, and the mesh's cuts (a neck, a mask's rim; not its mouth or eye openings)."""
    return auto_fixed(mesh.vertices, mesh.triangulate()[0], handles)


def compute_setup(obj: bpy.types.Object, library, handle_vertices=None):
    """Everything set-up writes, computed without touching ``obj``: (rig, basis, key offsets, mesh, notes).

    ``notes`` are ``(report level, message)`` for the user: the shell stiffened because a key folded at the
    default weights (INFO), or a key that folds even so (WARNING; see emotional_avatar/animation/fold_free.py).
    """
    if obj is None or obj.type != 'MESH':
        raise AvatarError("select the avatar's face mesh first")
    mesh = polymesh_from_mesh(obj.data)
    if handle_vertices is None:
        handle_vertices = place_avatar_handles(obj).vertices
    bag = mouth_bag(obj, mesh.n_vertices)           # a mouth set-up cut open: its bag follows the lips
    if bag is not None:                              # handles found again: each on its own lip, none on the bag
        handle_vertices = handles_on_mouth_cut(obj, mesh, handle_vertices)
    fixed = group_vertices(obj, FIXED_GROUP)
    if fixed is None:
        fixed = _auto_fixed(mesh, handle_vertices)
    followers, weights = (None, None) if bag is None else bag[:2]
    if bag is not None:
        fixed = np.setdiff1d(fixed, bag[2])          # the lips and the bag are never held still
    rig = AvatarRig.create(mesh, handle_vertices, np.setdiff1d(fixed, handle_vertices),
                           followers=followers, follower_weights=weights)
    fit = fit_fold_free(rig, mesh, avatar_patterns(library, rig.handle_positions(mesh)))
    return fit.rig, fit.basis, fit.offsets, mesh, _fold_notes(fit)


def _fold_notes(fit) -> list[tuple[str, str]]:
    def listed(folds):
        return ", ".join(f"'{name}' {count}" for name, count in folds.items())

    notes = []
    if fit.stiffened:
        notes.append(('INFO', f"At the default stiffness (ks {fit.first_ks:g}) keys folded the skin (inverted triangles: "
                     f"{listed(fit.first_folds)}): the shell was stiffened to ks {fit.rig.ks:g}"))
    if fit.folds:
        notes.append(('WARNING', f"Keys still fold the skin (inverted triangles: {listed(fit.folds)}): check the handles "
                     f"(Show Handle Markers) or paint the vertices to hold still into the vertex group '{FIXED_GROUP}'"))
    return notes


def owned_keys(obj: bpy.types.Object) -> set[str]:
    """Names of the shape keys that set-up made on ``obj`` (and may rewrite).

    An avatar set up before the list was kept (a rig but no list) owns the "EA " keys it has (set-up
    had overwritten any user key of those names); a damaged list owns nothing, so a user's key is
    never taken for ours.
    """
    text = obj.get(KEYS_PROP)
    if text is None:
        keys = obj.data.shape_keys.key_blocks if obj.data.shape_keys else []
        return {key.name for key in keys if key.name.startswith("EA ")} if RIG_PROP in obj else set()
    try:
        names = json.loads(text)
    except (TypeError, ValueError):
        return set()
    return {n for n in names if isinstance(n, str)} if isinstance(names, list) else set()


def planned_renames(obj: bpy.types.Object, names) -> dict[str, str]:
    """``{name: new name}`` for the user's own shape keys that carry one of set-up's ``names``.

    Set-up's names are reserved: a user key called "EA happy" would otherwise be overwritten silently.
    """
    if obj.data.shape_keys is None:
        return {}
    keys, ours, renames = obj.data.shape_keys.key_blocks, owned_keys(obj), {}
    taken = set(keys.keys())
    for name in names:
        if keys.get(name) is not None and name not in ours:
            candidate, n = f"{name} (user)", 2
            while candidate in taken:
                candidate, n = f"{name} (user {n})", n + 1
            renames[name] = candidate
            taken.add(candidate)
    return renames


def _apply_renames(obj: bpy.types.Object, renames: dict[str, str]) -> list[str]:
    keys = obj.data.shape_keys.key_blocks if obj.data.shape_keys else {}
    for name, new in renames.items():
        keys[name].name = new
    return [f"your shape key '{name}' was renamed '{new}': Avatar Set-up owns that name"
            for name, new in renames.items()]


def write_setup(obj: bpy.types.Object, rig: AvatarRig, basis, offsets: dict, mesh) -> list[str]:
    """Store the rig, the fixed group and the expression keys (our "EA " keys only) on ``obj``, and give
    its accessories the counterparts.

    Everything, the accessories' keys included, is computed before the first write: a damaged accessory
    binding fails the set-up with the face as it was. A user's key with one of our names is renamed
    (see ``planned_renames``); returns those messages for the operator to report.
    """
    names = [*offsets, LIVE_KEY]
    rest = mesh.vertices.astype(np.float32)
    renames = planned_renames(obj, names)
    current = face_key_offsets(obj)
    for name, new in renames.items():                   # the user's shapes live on under their new names
        current[new] = current.pop(name)
    ours = {**offsets, LIVE_KEY: np.zeros_like(rest)}
    accessory_keys = plan_accessory_keys(obj, {**current, **ours})      # raises before anything is written

    before = owned_keys(obj)
    renamed = _apply_renames(obj, renames)
    if obj.data.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
    keys = obj.data.shape_keys.key_blocks
    for name, offset in ours.items():
        key = keys.get(name) or obj.shape_key_add(name=name, from_mix=False)
        key.points.foreach_set("co", (rest + offset).ravel())
        key.slider_min, key.slider_max, key.value = -1.0, 2.0, 0.0
    group = obj.vertex_groups.get(FIXED_GROUP) or obj.vertex_groups.new(name=FIXED_GROUP)
    group.remove(list(range(len(obj.data.vertices))))
    group.add(rig.fixed_vertices.tolist(), 1.0, 'REPLACE')
    obj[KEYS_PROP] = json.dumps(sorted((before & set(keys.keys())) | set(names)))
    obj[RIG_PROP] = rig.to_json()
    obj.data.update()
    remember_basis(rig, basis)
    for accessory, planned in accessory_keys:
        write_planned_keys(accessory, planned)
    write_head_turn(obj, rig, mesh)                     # the neck bends with the head (head_turn.py)
    return renamed


def face_key_offsets(obj: bpy.types.Object) -> dict[str, np.ndarray]:
    """Offsets (n, 3) of every face shape key from the rest shape (Basis excluded)."""
    keys = obj.data.shape_keys.key_blocks if obj.data.shape_keys else []
    n = len(obj.data.vertices)
    rest = np.empty(n * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", rest)
    out, co = {}, np.empty(n * 3, dtype=np.float32)
    for key in list(keys)[1:]:
        key.points.foreach_get("co", co)
        out[key.name] = (co - rest).reshape(-1, 3)
    return out


def write_accessory_keys_for(obj: bpy.types.Object, progress=lambda done: None) -> None:
    """Give every registered accessory of ``obj`` the exact counterpart of each face shape key.

    ``progress(done)`` is called after each accessory.
    """
    planned = plan_accessory_keys(obj, face_key_offsets(obj))       # all computed before any is written
    for done, (accessory, keys) in enumerate(planned, 1):
        write_planned_keys(accessory, keys)
        progress(done)
