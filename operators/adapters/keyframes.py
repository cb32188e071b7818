"""Bulk keyframes: one fcurve per channel filled with ``keyframe_points.add`` + ``foreach_set``.

Works with Blender 4.2-4.3 (``action.fcurves``) and 4.4+/5.x layered actions
(``Action.fcurve_ensure_for_datablock`` creates the slot and channelbag as needed).
"""

from __future__ import annotations

import numpy as np
import bpy
from ...emotional_avatar.animation.keys import reduce_keys

BAKE_ACTION_SUFFIX = " EA bake"


def ensure_fcurve(id_data: bpy.types.ID, data_path: str, index: int = 0) -> bpy.types.FCurve:
    """The fcurve animating ``id_data.<data_path>[index]``, created with its action if needed."""
    anim = id_data.animation_data or id_data.animation_data_create()
    if anim.action is None:
        anim.action = bpy.data.actions.new(id_data.name + BAKE_ACTION_SUFFIX)
    action = anim.action
    if hasattr(action, "fcurve_ensure_for_datablock"):
        return action.fcurve_ensure_for_datablock(id_data, data_path, index=index)
    fcurves = action.fcurves
    return fcurves.find(data_path, index=index) or fcurves.new(data_path, index=index)


def write_keys(id_data: bpy.types.ID, data_path: str, frames: np.ndarray, values: np.ndarray,
               index: int = 0, tolerance: float = 0.0) -> bpy.types.FCurve:
    """Replace the keys of one channel by ``values`` at ``frames`` (linear interpolation).

    ``tolerance`` > 0 drops keys that the linear curve through the others reproduces that closely.
    """
    kept = reduce_keys(frames, values, tolerance)
    frames, values = np.asarray(frames)[kept], np.asarray(values)[kept]
    fcurve = ensure_fcurve(id_data, data_path, index)
    points = fcurve.keyframe_points
    points.clear()
    points.add(len(frames))
    co = np.empty(2 * len(frames), dtype=np.float32)
    co[0::2], co[1::2] = frames, values
    points.foreach_set("co", co)
    linear = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value
    points.foreach_set("interpolation", np.full(len(frames), linear, dtype=np.int32))
    fcurve.update()
    return fcurve


def _fcurve_collection(id_data: bpy.types.ID):
    """The collection holding ``id_data``'s fcurves (its action's, or its slot's channelbag in 4.4+
    layered actions), or None without animation."""
    anim = id_data.animation_data
    if anim is None or anim.action is None:
        return None
    action = anim.action
    if getattr(action, "is_action_layered", False) or not hasattr(action, "fcurves"):
        from bpy_extras import anim_utils

        channelbag = anim_utils.action_get_channelbag_for_slot(action, anim.action_slot)
        return channelbag.fcurves if channelbag is not None else None
    return action.fcurves


def fcurves_of(id_data: bpy.types.ID) -> list:
    """The fcurves animating ``id_data``."""
    collection = _fcurve_collection(id_data)
    return list(collection) if collection is not None else []


def remove_fcurves(id_data: bpy.types.ID, fcurves) -> None:
    """Remove ``fcurves`` (from ``fcurves_of(id_data)``) from ``id_data``'s animation."""
    collection = _fcurve_collection(id_data)
    for fcurve in fcurves if collection is not None else ():
        collection.remove(fcurve)


class KeyValues:
    """Writes shape-key values of one mesh in a single ``foreach_set``, without per-key RNA updates.

    Setting ``key.value`` one by one runs an RNA update and sends a notifier per key, and each notifier
    redraws the Properties editor, the Outliner and the sidebar every frame (seen in the real-Blender
    test). One bulk write plus a depsgraph tag changes the same values and redraws only the viewport.
    Values are clipped to each key's slider range, as ``key.value`` would.
    """

    def __init__(self, key_blocks, names):
        self.key_blocks = key_blocks
        self.index = {name: key_blocks.find(name) for name in names}
        self.low = np.array([k.slider_min for k in key_blocks], dtype=np.float32)
        self.high = np.array([k.slider_max for k in key_blocks], dtype=np.float32)
        self.values = np.zeros(len(key_blocks), dtype=np.float32)

    def write(self, values: dict) -> None:
        self.key_blocks.foreach_get("value", self.values)      # keys we do not drive keep theirs
        for name, value in values.items():
            i = self.index.get(name, -1)
            if i >= 0:
                self.values[i] = value
        np.clip(self.values, self.low, self.high, out=self.values)
        self.key_blocks.foreach_set("value", self.values)
