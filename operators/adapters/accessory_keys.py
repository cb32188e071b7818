"""An accessory's shape keys: the exact counterpart ``B_acc S (face key)`` of every face key, written at
set-up, and per frame (live mode) the live key through the composed map ``B_acc S B``."""

from __future__ import annotations

import numpy as np
import bpy

from ...emotional_avatar.accessories import AccessoryFollower
from ...emotional_avatar.accessories.rigid import RigidFollower
from ...emotional_avatar.errors import AvatarError
from .accessory_binding import accessories_of, follower_for
from .keyframes import KeyValues
from .meshes import polymesh_from_mesh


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

        self.values = KeyValues(keys, self.keys)

    def motion(self, handles: np.ndarray) -> np.ndarray:
        """The accessory's vertex motion (n_acc, 3) for a handle motion (100, 3): its contact points' rigid fit
        for a rigid prop, the composed linear map otherwise (live frames and baked mirror modes alike)."""
        if self.rigid is not None:
            return self.rigid.pose(self.composed @ handles)
        return self.composed @ handles

    def apply(self, values: dict, live_handles, live_key: str) -> None:
        self.values.write(values)
        if live_handles is not None:
            np.add(self.rest, self.motion(live_handles), out=self._live)
            self.keys[live_key].points.foreach_set("co", self._live.ravel())
        self.obj.data.update_tag()
