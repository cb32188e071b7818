"""Install the built extension zip into a clean user folder and report what happened, as JSON.

Run in its own process (``BLENDER_USER_RESOURCES`` must be set before bpy starts):
    BLENDER_USER_RESOURCES=/tmp/x python tests/blender/install_check.py build/extension/<zip> [video]

With a video, the installed extension also sets the avatar up and runs live mode on it for a few
frames (the modal operator driven with stand-in timer events: no event loop under the bpy module).
"""

import json
import sys

import bpy

MODULE = "bl_ext.user_default.emotional_avatar"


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


def unpacked_wheels():
    """Top-level names Blender unpacked from the extension's wheels for this Python."""
    import os

    site = os.path.join(bpy.utils.user_resource('EXTENSIONS'), ".local", "lib",
                        "python{:d}.{:d}".format(*sys.version_info[:2]), "site-packages")
    return sorted(os.listdir(site)) if os.path.isdir(site) else []


def live_frames(video, frames=20):
    """Set up the avatar, run live mode on ``video`` until ``frames`` results were applied, stop it."""
    import threading
    import time
    from types import SimpleNamespace

    bpy.ops.avatar.setup_avatar()
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind, settings.video_path, settings.loop_video = 'VIDEO', video, False
    started = sorted(bpy.ops.avatar.live())
    live = sys.modules[MODULE + ".operators.live"]
    run = live.active_run()
    timer = SimpleNamespace(type='TIMER', value='NOTHING')
    end = time.monotonic() + 60
    while run.applied < frames and time.monotonic() < end:
        run.operator.modal(bpy.context, timer)
        time.sleep(1 / 60)
    head = bpy.data.objects["Avatar Head"]
    values = {k.name: k.value for k in head.data.shape_keys.key_blocks if k.name.startswith("EA ")}
    stopped = sorted(bpy.ops.avatar.live_stop())
    return {"started": started, "applied": run.applied, "stopped": stopped, "values": values,
            "preview": "EA Camera Preview" in bpy.data.images, "running_after": live.active_run() is not None,
            "threads_after": [t.name for t in threading.enumerate() if t.name.startswith("emotional-avatar")]}


def main(zip_path, video=None):
    report = {"before": state()}
    result = bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True)
    report["install_result"] = sorted(result)
    report["installed"] = state()
    report["operator_result"] = sorted(bpy.ops.avatar.add_default_avatar())
    report["objects"] = sorted(o.name for o in bpy.data.objects)
    report["preferences"] = type(bpy.context.preferences.addons[MODULE].preferences).__name__
    if video:
        report["live"] = live_frames(video)
    import scipy, sklearn, cv2  # noqa: E401  the wheels Blender extracted (or the env's own)
    report["deps"] = [scipy.__version__, sklearn.__version__, cv2.__version__]
    report["wheels"] = unpacked_wheels()
    import addon_utils

    addon_utils.disable(MODULE, default_set=True)
    report["disabled"] = state()
    report["wheels_after_disable"] = unpacked_wheels()
    print("REPORT " + json.dumps(report))


if __name__ == "__main__":
    main(*sys.argv[1:3])
