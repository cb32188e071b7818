"""Apply the per-frame step to a set-up avatar in Blender (main thread only), and bake it to keys."""

from __future__ import annotations

import time

import numpy as np
import bpy
from mathutils import Matrix, Quaternion, Vector

from ..emotional_avatar.animation.defaults import expression_library
from ..emotional_avatar.animation.bake import BakeReport, analyze_for_bake
from ..emotional_avatar.animation.driver import AvatarDriver, DriveSettings
from ..emotional_avatar.animation.patterns import BLINK_KEYS, DETAIL_KEYS, GAZE_KEYS, LIVE_KEY, avatar_patterns
from ..emotional_avatar.errors import AvatarError
from .meshes import polymesh_from_mesh
from .rig import basis_for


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
    from .rig import read_rig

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
    from .accessories import accessories_of, follower_job
    from .rig import basis_job

    jobs = [basis_job(obj)] + [follower_job(a) for a in accessories_of(obj)]
    return [job for job in jobs if job is not None]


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
        from .accessories import LiveAccessory, accessories_of

        self.accessories = [LiveAccessory(a, self.basis, self.keys) for a in accessories_of(obj)]
        from .templates import TemplateChannels

        self.templates = TemplateChannels(obj)        # emotional templates' mix factors (may be empty)
        from .head_turn import ensure_hooks

        self.control = ensure_hooks(obj)              # the neck-bending turn's empty; None: turn the object
        p = Vector(self.rig.pivot)
        self._to_pivot, self._from_pivot = Matrix.Translation(p), Matrix.Translation(-p)
        self._pose, self._mix = self._live_channels()
        self._rotation_mode = obj.rotation_mode

    def _live_channels(self):
        """Notifier-free channels for the head's pose and the templates' mix (see live_channels.py)."""
        from .live_channels import LiveChannels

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


MIRROR_KEY_PREFIX = "EA mirror "
#: key tolerance is given for 0..1 weights; the head's channels scale it: metres (a 0.01 weight
#: tolerance keeps the head within 0.1 mm) and quaternion components (0.001 ~ 0.1 degree)
HEAD_TOLERANCE = {"location": 0.01, "rotation_quaternion": 0.1}
MAX_MIRROR_MODES = 16
MIRROR_ENERGY = 0.999


def _mirror_modes(live: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal modes of the live handle motion (T, 100, 3): (modes (k, 100, 3), coefficients (T, k)).

    Baked keys must be plain values, so the live per-vertex path is baked as a few shape keys
    ``B @ mode_i`` whose keyframed values reproduce the motion (to MIRROR_ENERGY of its energy).
    """
    flat = live.reshape(len(live), -1).astype(np.float64)
    u, sigma, vt = np.linalg.svd(flat, full_matrices=False)
    energy = np.cumsum(sigma ** 2) / max((sigma ** 2).sum(), 1e-18)
    k = int(min(MAX_MIRROR_MODES, np.searchsorted(energy, MIRROR_ENERGY) + 1, len(sigma)))
    return vt[:k].reshape(k, *live.shape[1:]), u[:, :k] * sigma[:k]


def bake_video(obj: bpy.types.Object, source, analyzer, settings: DriveSettings | None = None,
               frame_start: int = 1, progress=None, cancel=None) -> BakeReport:
    """Run ``source`` through analysis and the per-frame step; write keyframes for every frame.

    Keys: every "EA" shape-key value, the head's turn (the head-turn empty's quaternion; an avatar set up
    without one: the object's location + quaternion about the neck pivot) and,
    when ``mirror_mix`` > 0, the live motion as "EA mirror NN" keys. Nothing is written before the
    whole video has been analyzed, so a failure or a cancel leaves the object as it was. The modal
    operator runs the same two halves, ``analyze_for_bake`` on a worker and ``write_bake`` here.
    """
    avatar = LiveAvatar(obj, settings)
    report = analyze_for_bake(avatar.driver, source, analyzer, cancel, progress)
    return write_bake(obj, avatar, report, frame_start)


def write_bake(obj: bpy.types.Object, avatar: LiveAvatar, report: BakeReport, frame_start: int = 1,
               scene: bpy.types.Scene | None = None) -> BakeReport:
    """Keyframe an analyzed ``report`` onto ``obj`` (main thread): the only half of a bake that writes.

    ``scene`` is the one the bake started in (its frame rate and range; default: the current one). What
    an earlier bake keyed is cleared first (see ``clear_baked_channels``): the new bake owns the channels.
    """
    t0 = time.perf_counter()
    clear_baked_channels(obj, avatar)
    _write_bake(obj, avatar, frame_start, report.times, report.values, report.live, report.quats,
                scene or bpy.context.scene)
    report.stage_seconds["keyframes"] = time.perf_counter() - t0
    report.seconds += report.stage_seconds["keyframes"]
    return report


def _owned_paths(id_data) -> list:
    """The fcurves of ``id_data``'s action that a bake writes: set-up's "EA " keys (reserved names)."""
    from .keyframes import fcurves_of

    return [f for f in fcurves_of(id_data) if f.data_path.startswith('key_blocks["EA ')]


def clear_baked_channels(obj: bpy.types.Object, avatar: LiveAvatar) -> None:
    """Take out what an earlier bake keyed on ``obj`` and its accessories: every "EA " key's curve, the
    "EA mirror NN" keys themselves (a re-bake with fewer or no mirror modes left old ones playing), the head's
    transform curves and the head-turn empty's rotation curves when their action is a bake's own. (The
    templates' curves are rewritten whole.)"""
    from .keyframes import fcurves_of, remove_fcurves

    for target in (obj, *(a.obj for a in avatar.accessories)):
        shape_keys = target.data.shape_keys
        if shape_keys is None:
            continue
        remove_fcurves(shape_keys, _owned_paths(shape_keys))
        for key in [k for k in shape_keys.key_blocks if k.name.startswith(MIRROR_KEY_PREFIX)]:
            target.shape_key_remove(key)
    for mesh in avatar.eyes.meshes:                  # the eyeballs' gaze curves (they carry no mirror keys)
        remove_fcurves(mesh.shape_keys, _owned_paths(mesh.shape_keys))
    if _baked_by_us(obj):
        remove_fcurves(obj, [f for f in fcurves_of(obj) if f.data_path in ("location", "rotation_quaternion")])
    if avatar.control is not None and _baked_by_us(avatar.control):
        remove_fcurves(avatar.control, [f for f in fcurves_of(avatar.control) if f.data_path == "rotation_quaternion"])


def _baked_by_us(id_data) -> bool:
    """Whether ``id_data``'s action is one a bake made (a user's own action is never cleared)."""
    from .keyframes import BAKE_ACTION_SUFFIX

    action = id_data.animation_data.action if id_data.animation_data else None
    return action is not None and action.name.endswith(BAKE_ACTION_SUFFIX)


def _continuous(rotations: np.ndarray) -> np.ndarray:
    """Quaternions (T, 4) with signs flipped where needed: q and -q are one rotation, the curve stays smooth."""
    rotations = np.array(rotations, dtype=np.float64)
    flips = np.cumsum(np.r_[0, (rotations[1:] * rotations[:-1]).sum(1) < 0]) % 2 == 1
    rotations[flips] *= -1
    return rotations


def _write_head_keys(obj, avatar: LiveAvatar, frames, quats, tolerance: float) -> None:
    """The head's turn keyed: the control's rotation (the neck bends), or, without one, the object's transform."""
    from .keyframes import write_keys

    turn_tolerance = tolerance * HEAD_TOLERANCE["rotation_quaternion"]
    if avatar.control is not None:
        rotations = _continuous(np.asarray(quats) / np.linalg.norm(quats, axis=1, keepdims=True))
        for axis in range(4):
            write_keys(avatar.control, "rotation_quaternion", frames, rotations[:, axis], axis, turn_tolerance)
        return
    obj.rotation_mode = 'QUATERNION'
    parts = [avatar.head_matrix(q).decompose() for q in quats]
    locations = np.array([loc for loc, _, _ in parts])
    rotations = _continuous([rot for _, rot, _ in parts])
    for axis in range(3):
        write_keys(obj, "location", frames, locations[:, axis], axis, tolerance * HEAD_TOLERANCE["location"])
    for axis in range(4):
        write_keys(obj, "rotation_quaternion", frames, rotations[:, axis], axis, turn_tolerance)


def _write_bake(obj, avatar: LiveAvatar, frame_start: int, times, values, live, quats, scene) -> None:
    from .keyframes import write_keys

    fps = scene.render.fps / scene.render.fps_base
    frames = frame_start + times * fps
    names = [n for n in values[0] if n != LIVE_KEY]
    mix = avatar.driver.settings.mirror_mix
    channels = {name: np.array([v[name] for v in values]) for name in names}
    channels[LIVE_KEY] = np.zeros(len(frames))        # baked mirror motion lives in the "EA mirror" keys
    targets = [(obj, avatar.rest, lambda mode: avatar.basis.apply(mode))]
    targets += [(a.obj, a.rest, lambda mode, a=a: a.composed @ mode) for a in avatar.accessories]
    if mix > 0:
        modes, coefficients = _mirror_modes(live)
        for k, mode in enumerate(modes):
            name = f"{MIRROR_KEY_PREFIX}{k + 1:02d}"
            channels[name] = mix * coefficients[:, k]
            for target, rest, spread in targets:
                key = target.data.shape_keys.key_blocks.get(name) or target.shape_key_add(name=name, from_mix=False)
                key.slider_min, key.slider_max = -10.0, 10.0
                key.points.foreach_set("co", (rest + spread(mode.astype(np.float32))).ravel())
    tolerance = avatar.driver.settings.key_tolerance
    for shape_keys in [target.data.shape_keys for target, _, _ in targets] + [m.shape_keys for m in avatar.eyes.meshes]:
        for name, channel in channels.items():
            if name in shape_keys.key_blocks:         # blink keys are the face's, gaze keys the eyeballs'
                write_keys(shape_keys, f'key_blocks["{name}"].value', frames, channel, tolerance=tolerance)
    avatar.templates.write_keys(frames, channels)     # template mix factors, on the material's node tree
    if avatar.driver.settings.head_rotation:
        _write_head_keys(obj, avatar, frames, quats, tolerance)
    scene.frame_start = frame_start
    scene.frame_end = int(np.ceil(frames[-1]))
