"""The built zip validates, installs into a clean user folder, registers, and unregisters cleanly."""

import json
import os
import subprocess
import sys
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


def test_zip_installs_registers_and_unregisters(extension_zip, tmp_path):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    video = shared("video", "smile_neutral_640x360.mp4")
    result = subprocess.run([sys.executable, str(HERE / "install_check.py"), str(extension_zip), str(video)],
                            capture_output=True, text=True, env=env, timeout=600)
    line = next((l for l in result.stdout.splitlines() if l.startswith("REPORT ")), None)
    assert line, result.stdout[-3000:] + result.stderr[-3000:]
    report = json.loads(line[len("REPORT "):])
    assert report["before"]["enabled"] is False and report["before"]["classes"] == []
    assert report["install_result"] == ["FINISHED"]
    assert report["installed"]["enabled"] and report["installed"]["panel"] and report["installed"]["operator"]
    assert report["operator_result"] == ["FINISHED"]
    assert {"Avatar Head", "Avatar Eye.L", "Avatar Eye.R"} <= set(report["objects"])
    assert report["preferences"] == "AvatarPreferences"
    live = report["live"]                              # live mode from the installed zip, a video as the camera
    assert live["started"] == ["RUNNING_MODAL"] and live["applied"] >= 20 and live["stopped"] == ["FINISHED"]
    assert live["preview"] and not live["running_after"] and live["threads_after"] == []
    assert any(v != 0.0 for v in live["values"].values())     # the face moved (restored to 0 only on stop)
    disabled = report["disabled"]
    assert disabled["enabled"] is False and disabled["classes"] == []
    assert disabled["handlers"] == report["before"]["handlers"]
    # the wheels for this Python were unpacked into the user folder, and removed on disable
    assert {"scipy", "sklearn", "cv2", "joblib"} <= set(report["wheels"])
    assert not {"scipy", "sklearn", "cv2"} & set(report["wheels_after_disable"])
