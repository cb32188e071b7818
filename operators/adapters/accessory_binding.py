"""An accessory's binding, stored on it as JSON, and the follower that moves it with the face.

An accessory is a mesh object parented to the face with its binding in a custom property. Fitting a
follower from the binding costs about a second, so followers are cached per binding and mesh.
"""

from __future__ import annotations

import hashlib

import numpy as np
import bpy

from ...emotional_avatar.accessories import AccessoryFollower
from ...emotional_avatar.accessories.binding import Binding
from ...emotional_avatar.accessories.rigid import RigidFollower
from ...emotional_avatar.errors import AvatarError
from ...emotional_avatar.animation.rig import fingerprint
from ...emotional_avatar.mesh import PolyMesh
from .caches import DataCache
from .meshes import polymesh_from_mesh


BINDING_PROP = "emotional_avatar_binding"


FIT_PROP = "emotional_avatar_fit"          # JSON: the last registration's report (gap, penetration, convergence)


def accessories_of(face: bpy.types.Object) -> list[bpy.types.Object]:
    """Registered accessories of ``face`` (children carrying a binding)."""
    return [c for c in face.children if c.type == 'MESH' and BINDING_PROP in c]


def remember_follower(obj: bpy.types.Object, registration) -> None:
    """Cache the follower from the registration's own basis: fitting it again from the binding costs as
    much as the registration did (half of Add Default Accessories)."""
    key, binding, _ = _follower_inputs(obj)
    basis = getattr(registration, "basis", None)
    if binding.motion != "rigid" and basis is not None and np.array_equal(binding.accessory_vertices, basis.handles_):
        _follower_cache.put(key, AccessoryFollower(binding, registration.basis))


_follower_cache = DataCache("accessory followers", 16)    # (binding digest, fingerprint) -> follower


def _follower_inputs(obj: bpy.types.Object):
    """(cache key, binding, fitted mesh) read from ``obj``: everything the follower fit needs."""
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
