"""Where the calibration of an unsaved .blend goes: a fresh file in the user's private temp folder.

The issue: it always went to one fixed temp file, the write followed a planted symlink, and two unsaved
files overwrote each other.
"""

import os
import stat
import tempfile

import bpy

from panelkit import run_panel_calibration


def _private(folder) -> bool:
    info = os.lstat(folder)
    return stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid() and info.st_mode & 0o077 == 0


def test_two_unsaved_files_calibrate_to_their_own_files_past_a_planted_link(ext, empty_scene, tmp_path,
                                                                           monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    victim = tmp_path / "victim.txt"
    victim.write_text("another user's file")
    (tmp_path / "emotional_avatar_calibration.json").symlink_to(victim)      # the old fixed name, planted
    settings = bpy.context.scene.emotional_avatar
    settings.calibration_path = ""
    first = run_panel_calibration("smile_neutral_640x360.mp4", frames=3).out_path
    bpy.ops.wm.read_factory_settings(use_empty=True)                          # another unsaved file
    bpy.context.scene.emotional_avatar.calibration_path = ""
    second = run_panel_calibration("smile_neutral_640x360.mp4", frames=3).out_path
    assert first != second and first.is_file() and second.is_file()
    assert not first.is_symlink() and _private(first.parent) and first.parent == second.parent
    assert victim.read_text() == "another user's file"


def test_a_planted_private_folder_is_not_used(ext, empty_scene, tmp_path, monkeypatch):
    from emotional_avatar_extension.operators.calibrate import default_calibration_path

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir(mode=0o777)
    (tmp_path / f"emotional_avatar-{os.getuid()}").symlink_to(elsewhere)   # a link where the folder belongs
    path = default_calibration_path()
    assert elsewhere not in path.parents and _private(path.parent) and path.is_file()
    shared = tmp_path / "open"
    shared.mkdir()
    os.chmod(shared, 0o777)                                                   # a folder others can write in
    monkeypatch.setattr(tempfile, "tempdir", str(shared))
    (shared / f"emotional_avatar-{os.getuid()}").mkdir(mode=0o777)
    os.chmod(shared / f"emotional_avatar-{os.getuid()}", 0o777)
    assert _private(default_calibration_path().parent)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "mine.blend"))
    assert default_calibration_path() == tmp_path / "mine_calibration.json"   # a saved file: beside it
