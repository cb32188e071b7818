"""The live writer: the per-frame step applied to a set-up avatar in Blender (main thread only).

The bake writer (bake_writer.py) keys the same values over a whole video.
"""

from __future__ import annotations

import numpy as np
import bpy
from mathutils import Matrix, Quaternion, Vector

from ...emotional_avatar.animation.defaults import expression_library
from ...emotional_avatar.animation.driver import AvatarDriver, DriveSettings
from ...emotional_avatar.animation.patterns import BLINK_KEYS, DETAIL_KEYS, GAZE_KEYS, LIVE_KEY, avatar_patterns
from ...emotional_avatar.errors import AvatarError
from .accessory_binding import accessories_of, follower_job
from .accessory_keys import LiveAccessory
from .head_turn import ensure_hooks
from .keyframes import KeyValues
from .live_channels import LiveChannels
from .meshes import polymesh_from_mesh
from .rig import basis_for, basis_job, read_rig
from .template_channels import TemplateChannels


def _driver_for(rig, mesh, settings, library) -> tuple[AvatarDriver, dict]:
    """The per-frame driver of a rig on ``mesh`` and its key patterns (no basis fit: cheap)."""
    handles = rig.handle_positions(mesh)
    patterns = avatar_patterns(library or expression_library(), handles)
    detail_of_key = {key: name for name, key in DETAIL_KEYS.items()}
    details = {detail_of_key[k]: p for k, p in patterns.items() if k in detail_of_key}
    expressions = {k: p for k, p in patterns.items() if k not in detail_of_key}
    return AvatarDriver(handles, details, settings, expressions), patterns


def bake_driver(obj: bpy.types.Object, settings: DriveSettings | None = None) -> AvatarDriver:
    """The driver alone, for a bake worker: the step needs no basis, so a modal bake starts at once."""
    rig = read_rig(obj)
    if rig is None:
        raise AvatarError(f"'{obj.name}' is not set up: run Avatar Set-up first")
    mesh = polymesh_from_mesh(obj.data)
    rig.check(mesh)
    return _driver_for(rig, mesh, settings, None)[0]


def preparation_jobs(obj: bpy.types.Object) -> list:
    """Pure callables (safe on a worker) that fit and cache the bases ``LiveAvatar(obj)`` needs.

    The face basis and each accessory's follower take about a second each to fit; run on the bake
    worker they cost the UI nothing, and the LiveAvatar built for writing the keys finds them cached.
    """
    jobs = [basis_job(obj)] + [follower_job(a) for a in accessories_of(obj)]
    return [job for job in jobs if job is not None]


class EyeKeys:
    """The gaze keys of the face's eyeballs: one writer per eyeball mesh (the default avatar's two eyes share
    one). An avatar without gaze keys (its own eyes, or made before they existed) simply does not look around."""

    def __init__(self, face: bpy.types.Object):
        meshes = {c.data for c in face.children if c.type == 'MESH' and c.data.shape_keys is not None
                  and all(name in c.data.shape_keys.key_blocks for name in GAZE_KEYS.values())}
        self.meshes = sorted(meshes, key=lambda m: m.name)
        self.writers = [KeyValues(m.shape_keys.key_blocks, GAZE_KEYS.values()) for m in self.meshes]

    def write(self, values: dict) -> None:
        for mesh, writer in zip(self.meshes, self.writers):
            writer.write(values)
            mesh.update_tag()

    def reset(self) -> None:
        self.write({name: 0.0 for name in GAZE_KEYS.values()})


class LiveAvatar:
    """A set-up avatar ready for per-frame updates: basis, rest shape and rest transform cached.

    The head turns through its "EA Head Turn" empty (``control``; the neck bends, see head_turn.py); a face
    set up before the empty existed (``control`` None) turns as a whole object, as it did then.
    """

    def __init__(self, obj: bpy.types.Object, settings: DriveSettings | None = None, library=None):
        self.obj = obj
        self.rig, self.basis = basis_for(obj)
        mesh = polymesh_from_mesh(obj.data)
        self.driver, patterns = _driver_for(self.rig, mesh, settings, library)
        keys = obj.data.shape_keys.key_blocks if obj.data.shape_keys else {}
        missing = [k for k in (*patterns, LIVE_KEY) if k not in keys]
        if missing:
            raise AvatarError(f"'{obj.name}' lacks the shape keys {missing}: run Avatar Set-up again")
        self.keys = {name: keys[name] for name in (*patterns, LIVE_KEY)}
        # the lids' keys are the face's own (not handle patterns: accessories do not carry them); an avatar
        # made before they existed does not blink
        self.blink_keys = {name: keys[name] for name in BLINK_KEYS.values() if name in keys}
        self.values = KeyValues(keys, [*self.keys, *self.blink_keys])
        self.eyes = EyeKeys(obj)
        self.rest = mesh.vertices.astype(np.float32)
        self._live = np.empty_like(self.rest)
        self.rest_matrix = obj.matrix_world.copy()
        self.accessories = [LiveAccessory(a, self.basis, self.keys) for a in accessories_of(obj)]
        self.templates = TemplateChannels(obj)        # emotional templates' mix factors (may be empty)
        self.control = ensure_hooks(obj)              # the neck-bending turn's empty; None: turn the object
        p = Vector(self.rig.pivot)
        self._to_pivot, self._from_pivot = Matrix.Translation(p), Matrix.Translation(-p)
        self._pose, self._mix = self._live_channels()
        self._rotation_mode = obj.rotation_mode

    def _live_channels(self):
        """Notifier-free channels for the head's pose and the templates' mix (see live_channels.py)."""
        obj, control = self.obj, self.control
        pose = None
        if control is not None:                    # its local rotation is the turn itself, parent or not
            pose = LiveChannels(control, "ea_live_pose", [(control, "rotation_quaternion", i) for i in range(4)])
        elif obj.parent is None:                   # drivers set the local transform: world only without a parent
            pose = LiveChannels(obj, "ea_live_pose", [(obj, "location", i) for i in range(3)]
                                + [(obj, "rotation_quaternion", i) for i in range(4)])
        mix = LiveChannels(obj, "ea_live_templates", self.templates.channels()) if self.templates else None
        return pose, mix

    def _pose_values(self, matrix) -> list[float]:
        location, rotation, _ = matrix.decompose()
        return [*location, *rotation]

    def _current_pose(self) -> list[float]:
        """The pose channels' current values: the control's rotation, or the object's location + rotation."""
        if self.control is not None:
            return list(self.control.rotation_quaternion)
        return self._pose_values(self.obj.matrix_world)

    def _install_live_channels(self) -> None:
        """First frame: the drivers, from the head's current pose and the templates' current mix."""
        if self._pose is not None and not (self._pose.installed or self._pose.refused):
            self._rotation_mode = self.obj.rotation_mode
            if self._pose.install(self._current_pose()) and self.control is None:
                self.obj.rotation_mode = 'QUATERNION'
        if self._mix is not None and not (self._mix.installed or self._mix.refused):
            self._mix.install(self.templates.values())

    def suspend_live_channels(self) -> None:
        """Remove the drivers, keeping the head where it is (before a save; the next frame re-adds them)."""
        world = self.obj.matrix_world.copy()
        turn = self.control.rotation_quaternion.copy() if self.control is not None else None
        mix = self.templates.values() if self.templates else None
        for channels in (self._pose, self._mix):
            if channels is not None:
                channels.remove()
        self.obj.rotation_mode = self._rotation_mode
        self.obj.matrix_world = world
        if turn is not None:
            self.control.rotation_quaternion = turn
        if mix is not None:
            self.templates.set_values(mix)

    def head_matrix(self, quaternion) -> Matrix:
        """World matrix with the head turned by ``quaternion`` (w, x, y, z, avatar frame) about the neck."""
        rotation = Quaternion(tuple(quaternion)).to_matrix().to_4x4()
        return self.rest_matrix @ self._to_pivot @ rotation @ self._from_pivot

    def apply(self, frame) -> None:
        """Write one DriveFrame: key values, the live key's shape (``u = B u_H``), the head rotation."""
        self.values.write(frame.values)
        self.eyes.write(frame.values)
        if frame.live_handles is not None:
            np.add(self.rest, self.basis.apply(frame.live_handles), out=self._live)
            self.keys[LIVE_KEY].points.foreach_set("co", self._live.ravel())
        self.obj.data.update_tag()                 # re-evaluate the mesh; no notifier (see KeyValues)
        for accessory in self.accessories:
            accessory.apply(frame.values, frame.live_handles, LIVE_KEY)
        self._install_live_channels()
        if self._mix is None or not self._mix.write(self.templates.mix(frame.values)):
            self.templates.set(frame.values)
        if frame.head_quaternion is not None and self.driver.settings.head_rotation:
            self._turn(frame.head_quaternion)

    def _turn(self, quaternion) -> None:
        """The head turned by ``quaternion``: the control's rotation (the neck bends), else the whole object."""
        if self.control is not None:
            if self._pose is None or not self._pose.write(quaternion):
                self.control.rotation_quaternion = tuple(quaternion)
            return
        matrix = self.head_matrix(quaternion)
        if self._pose is None or not self._pose.write(self._pose_values(matrix)):
            self.obj.matrix_world = matrix

    def restore(self) -> None:
        """Back to the rest transform and neutral values, drivers removed (end of a live session)."""
        for channels in (self._pose, self._mix):
            if channels is not None:
                channels.remove()
        self.obj.rotation_mode = self._rotation_mode
        self.obj.matrix_world = self.rest_matrix
        if self.control is not None:
            self.control.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
        for keys in [self.keys, self.blink_keys] + [a.keys for a in self.accessories]:
            for key in keys.values():
                key.value = 0.0
        self.eyes.reset()
        self.templates.set({name: 0.0 for name in self.keys})


