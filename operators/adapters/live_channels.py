"""Channels live mode writes every frame (the head's pose, the templates' mix), without RNA notifiers.

Setting ``obj.matrix_world`` or a node socket's ``default_value`` runs an RNA update that sends a
notifier, and every such notifier redraws the Properties editor, the Outliner and the sidebar: once per
frame, measured in the real Blender (tests/real_blender). While live mode runs, drivers on those
channels read one float-array custom property of their source object instead (the head-turn empty for
the turn, the head for the templates' mix); a frame writes that property (an ID property: no update, no
notifier) and tags the source for the depsgraph, which re-evaluates the drivers (and the hooks that
follow the empty) and redraws only the viewport. The drivers are removed when live mode stops and before a file is saved,
so no file keeps them. A channel that already has a driver of the user's is written directly.
"""

from __future__ import annotations

import bpy


class LiveChannels:
    """Drivers from ``source[prop][k]`` to each ``(id_data, data_path, index)`` of ``channels``.

    ``write(values)`` sets all channels at once (``index`` -1 for a single value) and returns True; it
    returns False until ``install()`` succeeded, and the caller then writes the channels itself.
    """

    def __init__(self, source: bpy.types.ID, prop: str, channels: list[tuple[bpy.types.ID, str, int]]):
        self.source, self.prop, self.channels = source, prop, channels
        self.installed = False
        self.refused = False                 # a channel has a user's driver: written directly instead
        self._made_animation_data: list[bpy.types.ID] = []

    def _has_driver(self, id_data, path, index) -> bool:
        anim = id_data.animation_data
        return anim is not None and anim.drivers.find(path, index=max(index, 0)) is not None

    def install(self, values) -> bool:
        """Add the drivers, starting from ``values``; False (nothing changed) where a channel has one."""
        if any(self._has_driver(*channel) for channel in self.channels):
            self.refused = True
            return False
        self.source[self.prop] = [float(v) for v in values]
        for k, (id_data, path, index) in enumerate(self.channels):
            if id_data.animation_data is None and id_data not in self._made_animation_data:
                self._made_animation_data.append(id_data)
            driver = id_data.driver_add(path, index).driver
            driver.type = 'SUM'                   # no expression: nothing for Python to evaluate
            variable = driver.variables.new()
            variable.type = 'SINGLE_PROP'
            target = variable.targets[0]
            target.id_type, target.id = 'OBJECT', self.source
            target.data_path = f'["{self.prop}"][{k}]'
        self.installed = True
        return True

    def write(self, values) -> bool:
        """Set every channel through the drivers (no notifier); False when they are not installed."""
        if not self.installed or self.prop not in self.source:
            return False
        self.source[self.prop] = [float(v) for v in values]
        self.source.update_tag()
        return True

    def remove(self) -> None:
        """Take the drivers out (the channels keep their last values until animation re-evaluates)."""
        if not self.installed:
            return
        self.installed = False
        for id_data, path, index in self.channels:
            try:
                id_data.driver_remove(path, index)
            except (ReferenceError, TypeError, RuntimeError):     # the data went away meanwhile
                pass
        for id_data in self._made_animation_data:
            try:
                anim = id_data.animation_data
                if anim is not None and anim.action is None and not anim.drivers:
                    id_data.animation_data_clear()
            except ReferenceError:
                pass
        self._made_animation_data.clear()
        try:
            if self.prop in self.source:
                del self.source[self.prop]
        except ReferenceError:
            pass
