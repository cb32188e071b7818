"""The bake writer: a video analyzed frame by frame (pure array work), then keyframed onto the avatar.

``analyze_for_bake`` may run on a worker thread; ``write_bake`` writes on the main thread, after the whole
video is analyzed, so a cancelled or failed bake leaves the scene as it was.
"""

from __future__ import annotations

import time

import numpy as np
import bpy

from ...emotional_avatar.animation.bake import BakeReport, analyze_for_bake
from ...emotional_avatar.animation.driver import DriveSettings
from ...emotional_avatar.animation.patterns import LIVE_KEY
from .keyframes import BAKE_ACTION_SUFFIX, fcurves_of, remove_fcurves, write_keys
from .live_avatar import LiveAvatar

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
    return [f for f in fcurves_of(id_data) if f.data_path.startswith('key_blocks["EA ')]


def clear_baked_channels(obj: bpy.types.Object, avatar: LiveAvatar) -> None:
    """Take out what an earlier bake keyed on ``obj`` and its accessories: every "EA " key's curve, the
    "EA mirror NN" keys themselves (a re-bake with fewer or no mirror modes left old ones playing), the head's
    transform curves and the head-turn empty's rotation curves when their action is a bake's own. (The
    templates' curves are rewritten whole.)"""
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
    fps = scene.render.fps / scene.render.fps_base
    frames = frame_start + times * fps
    names = [n for n in values[0] if n != LIVE_KEY]
    mix = avatar.driver.settings.mirror_mix
    channels = {name: np.array([v[name] for v in values]) for name in names}
    channels[LIVE_KEY] = np.zeros(len(frames))        # baked mirror motion lives in the "EA mirror" keys
    targets = [(obj, avatar.rest, lambda mode: avatar.basis.apply(mode))]
    targets += [(a.obj, a.rest, a.motion) for a in avatar.accessories]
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
