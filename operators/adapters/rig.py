"""The rig that Avatar Set-up stores on the face (rig_setup.py writes it), read back; and its deformation
basis, fitted once per session and cached."""

from __future__ import annotations

import json

import numpy as np
import bpy

from ...emotional_avatar.animation.rig import AvatarRig
from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.templates.avatar import default_handle_vertices
from .caches import DataCache
from .meshes import polymesh_from_mesh

RIG_PROP = "emotional_avatar_rig"
KEYS_PROP = "emotional_avatar_keys"     # JSON list of the shape keys set-up made (ours to rewrite)
FIXED_GROUP = "EA Fixed"

_basis_cache = DataCache("deformation bases")      # (rig JSON digest, mesh fingerprint) -> DeformationBasis


def _basis_key(rig: AvatarRig) -> tuple[str, str]:
    """What a basis depends on: the rig (handles, fixed set, ks, kb) and the mesh it was fitted to."""
    import hashlib

    return hashlib.sha256(rig.to_json().encode()).hexdigest()[:32], rig.mesh_fingerprint


def read_rig(obj: bpy.types.Object) -> AvatarRig | None:
    """The rig stored on ``obj`` by set-up, or None; a damaged one raises InvalidInputError."""
    text = obj.get(RIG_PROP)
    return None if text is None else AvatarRig.from_json(text)


def known_handle_vertices(obj: bpy.types.Object) -> np.ndarray | None:
    """The handles of ``obj`` known without a render: its set-up rig's, else the default avatar's; else None."""
    rig = read_rig(obj)
    if rig is not None:
        rig.check(polymesh_from_mesh(obj.data))
        return rig.handle_vertices
    info = obj.get("emotional_avatar")
    if info:
        doc = json.loads(info)
        if doc.get("kind") == "default_avatar" and doc.get("vertex_count") == len(obj.data.vertices):
            return default_handle_vertices(len(obj.data.vertices))
    return None


def group_vertices(obj: bpy.types.Object, name: str) -> np.ndarray | None:
    group = obj.vertex_groups.get(name)
    if group is None:
        return None
    index = group.index
    return np.array([v.index for v in obj.data.vertices
                     if any(g.group == index and g.weight > 0.5 for g in v.groups)], dtype=np.int64)


def remember_basis(rig: AvatarRig, basis) -> None:
    """Cache the basis set-up just fitted, so live mode and bakes need not fit it again."""
    _basis_cache.put(_basis_key(rig), basis)


def basis_job(obj: bpy.types.Object):
    """A pure callable fitting and caching ``obj``'s basis (for a worker), or None when it is cached.

    The rig and mesh are read here, on the main thread; the closure touches no Blender data.
    """
    rig = read_rig(obj)
    if rig is None:
        return None
    key = _basis_key(rig)
    if key in _basis_cache:
        return None
    mesh = polymesh_from_mesh(obj.data)
    rig.check(mesh)

    def fit():
        _basis_cache.setdefault(key, rig.fit_basis(mesh))
    return fit


def basis_for(obj: bpy.types.Object):
    """(rig, basis) for a set-up object; recomputed once per session after a reload."""
    rig = read_rig(obj)
    if rig is None:
        raise AvatarError(f"'{obj.name}' is not set up: run Avatar Set-up first")
    mesh = polymesh_from_mesh(obj.data)
    rig.check(mesh)
    key = _basis_key(rig)
    if key not in _basis_cache:
        _basis_cache.put(key, rig.fit_basis(mesh))
    return rig, _basis_cache.get(key)
