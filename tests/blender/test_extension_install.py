"""The built zip validates, installs into a clean user folder, works, and unregisters cleanly.

The install check runs in a Python that has only what a user's Blender has: the stdlib, bpy and numpy
(Blender's own). Everything else (scipy, scikit-learn, OpenCV and what they import) must come from the
wheels in the zip, so a wheel missing from the manifest fails here, as it would for the user.
"""

import importlib.util
import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from testdata import ROOT, shared

HERE = Path(__file__).resolve().parent


def _newest_source() -> float:
    """Newest modification time among the files that go into the zip."""
    folders = [ROOT / "emotional_avatar", ROOT / "operators", ROOT / "panels"]
    files = [ROOT / "__init__.py", ROOT / "blender_manifest.toml"]
    files += [f for d in folders for f in d.rglob("*") if f.is_file() and "__pycache__" not in f.parts]
    return max(f.stat().st_mtime for f in files)


@pytest.fixture(scope="module")
def extension_zip():
    """The linux-x64 zip that scripts/test.sh builds; rebuilt here when a source is newer than it."""
    zips = sorted((ROOT / "build" / "extension").glob("emotional_avatar-*-linux_x64.zip"))
    if not zips or zips[-1].stat().st_mtime < _newest_source():
        subprocess.run([sys.executable, str(ROOT / "scripts" / "build_extension.py"),
                        "--platform", "linux-x64"], check=True, cwd=ROOT)
        zips = sorted((ROOT / "build" / "extension").glob("emotional_avatar-*-linux_x64.zip"))
    return zips[-1]


def test_manifest_validates():
    sys.path.insert(0, str(ROOT / "scripts"))
    from build_extension import blender_ext_cli

    result = subprocess.run([sys.executable, str(blender_ext_cli()), "validate", str(ROOT)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


# Run as `python -I -S -c BOOTSTRAP <modules> install_check.py <args>`. -I: no PYTHON* variables, no user
# site, no script folder on sys.path; -S: no site-packages. The folder of Blender's own modules is appended.
BOOTSTRAP = ("import runpy, sys; sys.path.append(sys.argv[1]); sys.argv = sys.argv[2:]; "
             "runpy.run_path(sys.argv[0], run_name='__main__')")
BLENDER_OWN = ("bpy", "bpy-*.dist-info", "numpy", "numpy-*.dist-info", "numpy.libs")   # what the bpy wheel installs


def blender_modules(into: Path) -> Path:
    """A folder of symlinks to what Blender's Python has besides the stdlib: bpy (the module) and numpy."""
    site = Path(importlib.util.find_spec("bpy").submodule_search_locations[0]).parent
    into.mkdir()
    for pattern in BLENDER_OWN:
        for path in site.glob(pattern):
            (into / path.name).symlink_to(path)
    assert (into / "bpy").is_dir() and (into / "numpy").is_dir()
    return into


def stray_paths(paths, allowed, wheel_site) -> list[str]:
    """The ``paths`` under none of the ``allowed`` folders, or in a site-packages other than ``wheel_site``."""
    def under(path, folder):
        return path == folder or path.startswith(folder + os.sep)

    return [p for p in paths if not any(under(p, a) for a in allowed)
            or "site-packages" in Path(p).parts and not under(p, wheel_site)]


def test_zip_installs_and_works_with_only_its_own_wheels(extension_zip, tmp_path):
    user = tmp_path / "user"
    modules = blender_modules(tmp_path / "blender_modules")
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(user))
    video = shared("video", "smile_neutral_640x360.mp4")
    cmd = [sys.executable, "-I", "-S", "-c", BOOTSTRAP, str(modules), str(HERE / "install_check.py"),
           str(extension_zip), str(video)]
    result = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    line = next((l for l in result.stdout.splitlines() if l.startswith("REPORT ")), None)
    assert line, result.stdout[-3000:] + result.stderr[-3000:]
    report = json.loads(line[len("REPORT "):])
    assert "error" not in report, report["error"] + result.stderr[-3000:]
    assert report["before"]["enabled"] is False and report["before"]["classes"] == []
    assert report["install_result"] == ["FINISHED"]
    assert report["installed"]["enabled"] and report["installed"]["panel"] and report["installed"]["operator"]

    # where each module came from: the extension's wheels, Blender's own modules, or the stdlib
    wheel_site = report["wheel_site"]
    assert wheel_site.startswith(str(user) + os.sep)
    for name in ("cloudpickle", "joblib", "threadpoolctl", "scipy", "sklearn", "cv2"):
        assert report["deps"][name]["file"].startswith(wheel_site + os.sep), (name, report["deps"][name])
    assert report["deps"]["numpy"]["file"].startswith(str(modules / "numpy") + os.sep)
    stdlib = {sysconfig.get_path("stdlib"), sysconfig.get_path("platstdlib")}
    stdlib_zip = Path(sysconfig.get_path("stdlib")).with_name("python{}{}.zip".format(*sys.version_info[:2]))
    allowed = [str(modules), str(user), *stdlib, str(stdlib_zip)]
    assert stray_paths(report["sys_path"], allowed, wheel_site) == []
    strays = stray_paths(report["module_files"].values(), allowed, wheel_site)
    assert strays == [], {n: f for n, f in report["module_files"].items() if f in strays}

    assert report["operator_result"] == ["FINISHED"]
    assert {"Avatar Head", "Avatar Eye.L", "Avatar Eye.R"} <= set(report["objects"])
    assert report["preferences"] == "AvatarPreferences"
    live = report["live"]                              # live mode from the installed zip, a video as the camera
    assert live["started"] == ["RUNNING_MODAL"] and live["applied"] >= 20 and live["stopped"] == ["FINISHED"]
    assert live["preview"] and not live["running_after"] and live["threads_after"] == []
    assert any(v != 0.0 for v in live["values"].values())     # the face moved (restored to 0 only on stop)

    calibration = report["calibration"]                # the wizard: scikit-learn trains the user's classifier
    assert calibration["started"] == ["RUNNING_MODAL"], calibration
    assert calibration["finished"] == ["FINISHED"] and calibration["stage"] == "done", calibration
    assert calibration["recorded"] == {"neutral": 8, "happy": 8}
    assert calibration["saved_kind"] == "emotional_avatar.calibration"
    assert calibration["saved_labels"] == ["happy", "neutral"] and calibration["classes"] == ["neutral", "happy"]
    assert calibration["accuracy"] >= 0.9 and calibration["threads_after"] == []

    bake = report["bake"]                              # the video baked with that calibration (EXEC)
    assert bake["result"] == ["FINISHED"] and bake["action"] and bake["head_animated"]
    assert bake["frame_end"] >= 55                     # 72 frames at 30 fps on a 24 fps timeline
    assert {"EA happy", "EA sad", "EA detail mouth open"} <= set(bake["keyed_keys"])
    assert bake["keyframes"] == 72 * len(bake["keyed_keys"])      # a key per video frame on each
    assert bake["happy"][1] > bake["happy"][0] + 0.2    # smiling at frame 45, not at frame 1

    disabled = report["disabled"]
    assert disabled["enabled"] is False and disabled["classes"] == []
    assert disabled["handlers"] == report["before"]["handlers"]
    # the wheels for this Python were unpacked into the user folder, and removed on disable
    assert {"scipy", "sklearn", "cv2", "joblib", "cloudpickle", "threadpoolctl.py"} <= set(report["wheels"])
    assert not {"scipy", "sklearn", "cv2"} & set(report["wheels_after_disable"])
