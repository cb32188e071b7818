"""Install the built extension zip into a clean user folder and report what happened, as JSON.

Run in its own process (``BLENDER_USER_RESOURCES`` must be set before bpy starts):
    BLENDER_USER_RESOURCES=/tmp/x python tests/blender/install_check.py build/extension/<zip>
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


def main(zip_path):
    report = {"before": state()}
    result = bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True)
    report["install_result"] = sorted(result)
    report["installed"] = state()
    report["operator_result"] = sorted(bpy.ops.avatar.add_default_avatar())
    report["objects"] = sorted(o.name for o in bpy.data.objects)
    import scipy, sklearn, cv2  # noqa: E401  the wheels Blender extracted (or the env's own)
    report["deps"] = [scipy.__version__, sklearn.__version__, cv2.__version__]
    report["wheels"] = unpacked_wheels()
    import addon_utils

    addon_utils.disable(MODULE, default_set=True)
    report["disabled"] = state()
    report["wheels_after_disable"] = unpacked_wheels()
    print("REPORT " + json.dumps(report))


if __name__ == "__main__":
    main(sys.argv[1])
