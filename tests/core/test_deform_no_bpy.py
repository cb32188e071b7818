"""The deformation and accessory core never imports Blender."""

import subprocess
import sys


def test_core_imports_without_bpy():
    code = ("import sys, emotional_avatar.deform, emotional_avatar.accessories, emotional_avatar.accessories.default, "
            "emotional_avatar.cli.register; assert 'bpy' not in sys.modules, 'bpy imported'")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
