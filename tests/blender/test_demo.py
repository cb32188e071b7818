"""The demo job end to end, as a pipeline user runs it."""

import subprocess
import sys

import numpy as np

from testdata import ROOT


def _run_demo(out, *extra):
    return subprocess.run([sys.executable, "-m", "emotional_avatar", "demo", "--out", str(out), *extra],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)


def _check_outputs(out):
    import cv2

    assert (out / "avatar.blend").stat().st_size > 100_000
    image = cv2.imread(str(out / "avatar.png"))
    assert image is not None
    h, w = image.shape[:2]
    centre = image[h // 3: 2 * h // 3, w // 3: 2 * w // 3].astype(float)
    corner = image[: h // 10, : w // 10].astype(float)
    assert centre.std() > 5                                    # shaded face, not a flat fill
    assert abs(centre.mean() - corner.mean()) > 20             # the head stands out from the background
    # skin is warm: red above blue in the face (OpenCV images are BGR)
    assert centre[..., 2].mean() > centre[..., 0].mean() + 10
    return image


def test_demo_bakes_the_sample_and_renders_a_contact_sheet(tmp_path):
    import cv2

    result = _run_demo(tmp_path, "--resolution", "256", "256", "--samples", "4", "--sheet-frames", "2")
    assert result.returncode == 0, result.stderr[-2000:]
    _check_outputs(tmp_path)
    assert "baked 472 frames" in result.stdout
    # quiet by default: Cycles' progress goes to the log, the terminal keeps the stages and the summary
    lines = (result.stdout + result.stderr).splitlines()
    assert len(lines) < 30 and not any("Sample" in line or "Fra:" in line for line in lines), lines
    for figure in ("avatar set up (", "frames/s", "stages: ", "labels: ", "rendered ", "contact_sheet.png  "):
        assert figure in result.stdout, figure
    log = (tmp_path / "blender.log").read_text()                # Blender 4.5 and 5.x word their logs apart
    assert "Saved:" in log and "contact_sheet" not in result.stderr
    sheet = cv2.imread(str(tmp_path / "contact_sheet.png"))
    assert sheet is not None and sheet.shape[0] == 240 and sheet.std() > 10     # one row: 2 frames + renders


def test_demo_blend_reloads_with_the_avatar(tmp_path):
    result = _run_demo(tmp_path, "--engine", "workbench", "--resolution", "200", "200", "--no-bake")
    assert result.returncode == 0, result.stderr[-2000:]
    _check_outputs(tmp_path)
    check = ("import bpy, sys; bpy.ops.wm.open_mainfile(filepath=sys.argv[1]); "
             "h = bpy.data.objects['Avatar Head']; "
             "names = set(h.data.shape_keys.key_blocks.keys()); "
             "print(len(h.data.vertices), len(names), 'emotional_avatar_rig' in h, "
             "'EA happy' in names and 'jawOpen' in names, sum('Topknot' in c.name for c in h.children))")
    reopened = subprocess.run([sys.executable, "-c", check, str(tmp_path / "avatar.blend")],
                              capture_output=True, text=True, timeout=300)
    assert reopened.returncode == 0, reopened.stderr[-2000:]
    count, keys, rigged, named, beards = reopened.stdout.split()[-5:]
    assert int(count) > 3000 and int(keys) == 62 and rigged == "True" and named == "True" and beards == "1"   # 62: 52 face units, 6 EA keys, EA live, EA blink L/R, the basis; its topknot
