"""Second Blender process: open the saved scene with the installed extension and report its keys.

    blender --background OUT/scene.blend --python reopen.py -- OUT
"""

import json
import sys
from pathlib import Path

import bpy

MODULE = "bl_ext.user_default.emotional_avatar"
OUT = Path(sys.argv[sys.argv.index("--") + 1])

head = bpy.data.objects.get("Avatar Head")
keys = {}
if head is not None and head.data.shape_keys and head.data.shape_keys.animation_data:
    action = head.data.shape_keys.animation_data.action
    keys = {fc.data_path: len(fc.keyframe_points) for fc in action.fcurves} if action else {}
scene = bpy.context.scene
(OUT / "reopen.json").write_text(json.dumps({
    "file": bpy.data.filepath,
    "enabled": MODULE in bpy.context.preferences.addons,
    "settings": hasattr(scene, "emotional_avatar"),
    "objects": sorted(o.name for o in bpy.data.objects),
    "keys": keys,
    "frame_range": [scene.frame_start, scene.frame_end],
}, indent=1))
