"""Install the built extension zip into a clean user folder, use it, and report what happened, as JSON.

Run in its own process (``BLENDER_USER_RESOURCES`` must be set before bpy starts):
    BLENDER_USER_RESOURCES=/tmp/x python tests/blender/install_check.py build/extension/<zip> [video]

test_extension_install.py runs it in an isolated Python (``-I -S``) that sees only the stdlib, bpy and
numpy, as a user's Blender does: every other module must come from the wheels in the zip.

With a video, the installed extension also sets the avatar up, runs live mode on it for a few frames,
calibrates on it (neutral and happy) and bakes it with that calibration (the modal operators are
driven with stand-in timer events: no event loop under the bpy module). The report lists, besides
each stage, ``sys.path`` and the file of every imported module, for the test to check where they came from.
On an error the report so far is printed with the traceback under ``error``.
"""

import json
import os
import sys
import time
import traceback
from types import SimpleNamespace

import bpy

MODULE = "bl_ext.user_default.emotional_avatar"
DEPS = ("scipy", "sklearn", "cv2", "joblib", "threadpoolctl", "cloudpickle", "numpy")   # sklearn imports joblib, cloudpickle
TIMER = SimpleNamespace(type='TIMER', value='NOTHING')


def state():
    handlers = {name: len(getattr(bpy.app.handlers, name)) for name in dir(bpy.app.handlers)
                if isinstance(getattr(bpy.app.handlers, name), list)}
    return {
        "enabled": MODULE in bpy.context.preferences.addons,
        "panel": hasattr(bpy.types, "VIEW3D_PT_emotional_avatar"),
        "operator": hasattr(bpy.types, "AVATAR_OT_add_default_avatar"),
        "classes": sorted(name for name in dir(bpy.types) if "emotional_avatar" in name.lower()
                          or name.startswith("AVATAR_OT")),
        "handlers": handlers,
    }


def wheel_site():
    """Where Blender unpacks the extension's wheels for this Python."""
    return os.path.join(bpy.utils.user_resource('EXTENSIONS'), ".local", "lib",
                        "python{:d}.{:d}".format(*sys.version_info[:2]), "site-packages")


def unpacked_wheels():
    """Top-level names Blender unpacked from the extension's wheels for this Python."""
    site = wheel_site()
    return sorted(os.listdir(site)) if os.path.isdir(site) else []


def our_threads():
    import threading

    return [t.name for t in threading.enumerate() if t.name.startswith("emotional-avatar")]


def drive(operator, timeout):
    """Call ``operator.modal`` with timer events until it stops passing through; its last result."""
    result, end = {'PASS_THROUGH'}, time.monotonic() + timeout
    while result == {'PASS_THROUGH'} and time.monotonic() < end:
        result = operator.modal(bpy.context, TIMER)
        time.sleep(1 / 60)
    return sorted(result)


def dependencies():
    """Version and file of each run-time dependency, imported the way the extension imports them."""
    import importlib

    found = {}
    for name in DEPS:
        module = importlib.import_module(name)
        found[name] = {"version": getattr(module, "__version__", ""), "file": module.__file__}
    return found


def live_frames(video, frames=20):
    """Set up the avatar, run live mode on ``video`` until ``frames`` results were applied, stop it."""
    bpy.ops.avatar.setup_avatar()
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind, settings.video_path, settings.loop_video = 'VIDEO', video, False
    started = sorted(bpy.ops.avatar.live())
    live = sys.modules[MODULE + ".operators.live"]
    run = live.active_run()
    end = time.monotonic() + 60
    while run.applied < frames and time.monotonic() < end:
        run.operator.modal(bpy.context, TIMER)
        time.sleep(1 / 60)
    head = bpy.data.objects["Avatar Head"]
    values = {k.name: k.value for k in head.data.shape_keys.key_blocks if k.name.startswith("EA ")}
    stopped = sorted(bpy.ops.avatar.live_stop())
    return {"started": started, "applied": run.applied, "stopped": stopped, "values": values,
            "preview": "EA Camera Preview" in bpy.data.images, "running_after": live.active_run() is not None,
            "threads_after": our_threads()}


def calibration(video, out_path):
    """The calibration wizard on ``video``: 8 frames each of neutral and happy after a 0.3 s countdown."""
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind, settings.video_path = 'VIDEO', video
    settings.calibration_classes = (True, True, False, False, False)
    settings.calibration_frames, settings.calibration_countdown = 8, 0.3
    settings.calibration_takes = 1          # the smile video has one neutral stretch: one take each
    settings.calibration_path = out_path
    started = sorted(bpy.ops.avatar.calibrate())
    run = sys.modules[MODULE + ".operators.calibrate"].active_calibration()
    finished = drive(run.operator, timeout=90)
    saved = json.loads(open(out_path).read()) if os.path.isfile(out_path) else {}
    report = json.loads(settings.calibration_report or "{}")
    return {"started": started, "finished": finished, "stage": settings.calibration_stage,
            "recorded": {label: len(frames) for label, frames in run.wizard.landmarks.items()},
            "saved_kind": saved.get("kind"), "saved_labels": sorted(set(saved.get("labels", []))),
            "classes": report.get("classes"), "error": report.get("error"),
            "accuracy": settings.calibration_accuracy, "threads_after": our_threads()}


def bake(video, calibration_path):
    """Bake ``video`` onto the avatar with the user's calibration (the EXEC path, as scripts call it)."""
    head = bpy.data.objects["Avatar Head"]
    bpy.context.view_layer.objects.active = head
    result = sorted(bpy.ops.avatar.bake_video(filepath=video, calibration=calibration_path, frame_start=1))
    keys = head.data.shape_keys
    action = keys.animation_data.action if keys.animation_data else None
    scene = bpy.context.scene
    happy = []
    for frame in (1, 45):                    # neutral at the start; 1.83 s in, video frame 55: smiling
        scene.frame_set(frame)
        happy.append(keys.key_blocks["EA happy"].value)
    return {"result": result, "action": action is not None, "frame_end": scene.frame_end,
            "keyed_keys": sorted({fc.data_path.split('"')[1] for fc in fcurves(keys)}),
            "keyframes": sum(len(fc.keyframe_points) for fc in fcurves(keys)),
            "happy": happy, "head_animated": any(o.animation_data is not None for o in (head, *head.children)
                                                 if o.name.startswith("EA Head Turn") or o is head)}


def fcurves(id_data):
    """The F-curves of ``id_data``'s action (in its slot's channel bag from Blender 5 on)."""
    from bpy_extras import anim_utils

    anim = id_data.animation_data
    if anim is None or anim.action is None:
        return []
    if bpy.app.version < (5, 0, 0):
        return list(anim.action.fcurves)
    return list(anim_utils.action_get_channelbag_for_slot(anim.action, anim.action_slot).fcurves)


def main(zip_path, video=None):
    report = {"before": state()}
    try:
        result = bpy.ops.extensions.package_install_files(
            filepath=zip_path, repo="user_default", enable_on_install=True)
        report["install_result"] = sorted(result)
        report["installed"] = state()
        report["wheel_site"] = wheel_site()
        report["deps"] = dependencies()
        report["operator_result"] = sorted(bpy.ops.avatar.add_default_avatar())
        report["objects"] = sorted(o.name for o in bpy.data.objects)
        report["preferences"] = type(bpy.context.preferences.addons[MODULE].preferences).__name__
        if video:
            report["live"] = live_frames(video)
            calibration_path = os.path.join(os.environ["BLENDER_USER_RESOURCES"], "calibration.json")
            report["calibration"] = calibration(video, calibration_path)
            report["bake"] = bake(video, calibration_path)
        report["wheels"] = unpacked_wheels()
        report["sys_path"] = list(sys.path)
        report["module_files"] = {name: m.__file__ for name, m in list(sys.modules.items())   # not "[bl_ext]"
                                  if os.path.isabs(getattr(m, "__file__", None) or "") and m.__file__ != __file__}
        import addon_utils

        addon_utils.disable(MODULE, default_set=True)
        report["disabled"] = state()
        report["wheels_after_disable"] = unpacked_wheels()
    except Exception:
        report["error"] = traceback.format_exc()
    print("REPORT " + json.dumps(report))


if __name__ == "__main__":
    main(*sys.argv[1:3])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)                     # bpy 4.5 can hang in its exit destructors (see tests/conftest.py)
