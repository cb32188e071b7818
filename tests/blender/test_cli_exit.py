"""The CLI returns once its output is flushed, even after opening a .blend with a Python-expression driver.

bpy 4.5 as a module used to hang forever at interpreter exit after such a file was opened
(``bake --blend rig.blend`` printed "saved ..." and never returned), on the error path too.
"""

import subprocess
import sys

import bpy

from testdata import ROOT, shared

EXIT_TIMEOUT = 120          # s; the command itself takes a few seconds


def _blend_with_python_driver(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    driver = cube.driver_add("location", 2).driver
    driver.type = 'SCRIPTED'
    driver.expression = "max([frame, 1]) * 0.0"      # a list: Blender's simple-expression evaluator cannot
    bpy.ops.wm.save_as_mainfile(filepath=str(path))


def test_cli_exits_after_opening_a_blend_with_a_python_driver(tmp_path):
    blend = tmp_path / "driver.blend"
    _blend_with_python_driver(blend)
    command = [sys.executable, "-m", "emotional_avatar", "bake", "--blend", str(blend),
               "--video", str(shared("video", "smile_neutral_640x360.mp4")), "--out", str(tmp_path / "out.blend")]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=EXIT_TIMEOUT)
    assert result.returncode == 2, result.stdout[-2000:] + result.stderr[-2000:]
    assert "error:" in result.stderr and "Traceback" not in result.stderr
