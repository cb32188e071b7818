"""Nothing lost: every output goes through one writer (temp beside the target, fsync, rename), and the CLI
checks its output paths before any work. Kill during write, full disk, read-only target, output == input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from emotional_avatar.cli import main
from emotional_avatar.errors import AvatarError, OutputError
from emotional_avatar.files import atomic_write, check_output, keep_backup, write_text
from testdata import ROOT, shared

SMILE = ("video", "smile_neutral_640x360.mp4")
PREVIOUS = json.dumps({"schema": 1, "kind": "emotional_avatar.analysis", "frames": ["the user's previous result"]})


def _one_error_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


@pytest.fixture
def tmpfs(tmp_path):
    """``tmpfs(size)`` mounts a small tmpfs (the tests run as root, as CI does): a disk that fills up."""
    mounted = []

    def mount(size: str = "64k") -> Path:
        folder = tmp_path / f"disk{len(mounted)}"
        folder.mkdir()
        subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], check=True)
        mounted.append(folder)
        return folder

    yield mount
    for folder in mounted:
        subprocess.run(["umount", str(folder)], check=True)


@pytest.fixture
def small_disk(tmpfs):
    """A 64 KiB disk."""
    return tmpfs("64k")


def _fill(path: Path) -> None:
    """Fill the disk to the last block."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT)
    try:
        while os.write(fd, b"\0" * 1024):
            pass
    except OSError:
        pass
    finally:
        os.close(fd)


def test_analyze_killed_while_writing_keeps_the_previous_result(tmp_path):
    """The issue's case: analyze killed during its write left invalid JSON, and the old file was gone."""
    out = tmp_path / "result.json"
    out.write_text(PREVIOUS)
    script = textwrap.dedent(f"""
        import json, sys, time
        def slow_dump(doc, handle):                  # half the result written, then the process is killed
            text = json.dumps(doc)
            handle.write(text[: len(text) // 2]); handle.flush()
            print("writing", flush=True); time.sleep(120)
        json.dump = slow_dump
        from emotional_avatar.cli import main
        main(["analyze", "--video", {str(shared(*SMILE))!r}, "--max-frames", "3", "--out", {str(out)!r}])
    """)
    child = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "writing"
        child.send_signal(signal.SIGKILL)
    finally:
        child.wait(timeout=60)
    assert child.returncode == -signal.SIGKILL
    assert out.read_text() == PREVIOUS
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"] or all(
        p.name.startswith(".result.json.") for p in tmp_path.iterdir() if p != out)


def test_a_failing_write_keeps_the_previous_file_and_removes_its_temp(tmp_path, monkeypatch):
    out = tmp_path / "result.json"
    out.write_text(PREVIOUS)
    with pytest.raises(RuntimeError, match="midway"):
        with atomic_write(out) as handle:
            handle.write('{"half": ')
            raise RuntimeError("failed midway")
    assert out.read_text() == PREVIOUS and sorted(tmp_path.iterdir()) == [out]

    def no_fsync(fd):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "fsync", no_fsync)
    assert main(["analyze", "--video", str(shared(*SMILE)), "--max-frames", "2", "--out", str(out)]) == 2
    assert out.read_text() == PREVIOUS and sorted(tmp_path.iterdir()) == [out]


def test_full_disk_keeps_the_previous_file_with_one_line(small_disk):
    from emotional_avatar.animation.defaults import expression_library
    from emotional_avatar.animation.displacements import load_sets, save_sets

    sets = expression_library().sets                       # the shipped sets: ~1 MB of JSON, more than the disk
    out = small_disk / "mine.json"
    save_sets(out, {}, provenance={"how": "the user's previous file"})
    before = out.read_bytes()
    with pytest.raises(OutputError) as caught:
        save_sets(out, sets)
    message = str(caught.value)
    assert "\n" not in message and "No space left" in message and "previous file is unchanged" in message
    assert out.read_bytes() == before and load_sets(out) == ({}, {})
    assert sorted(p.name for p in small_disk.iterdir()) == ["mine.json"]    # no temp left filling the disk


def test_full_disk_keeps_the_previous_calibration(tmpfs):
    """The issue's case: calibrate --out on a full disk destroyed the previous calibration."""
    from emotional_avatar.expression import persist
    from emotional_avatar.expression.calibration import calibrate
    from trackdata import SMILE as SMILE_NAME, landmarks, segment_labels

    marks, labels = landmarks(SMILE_NAME), segment_labels(SMILE_NAME)
    classifier, report = calibrate({c: marks[labels[:len(marks)] == c] for c in ("neutral", "happy")}, folds=3)
    small_disk = tmpfs("4m")
    out = small_disk / "me.json"
    persist.save(classifier, out, report)                     # the previous calibration fits on the disk
    before = out.read_bytes()
    _fill(small_disk / "filler")
    with pytest.raises(OutputError, match="No space left") as caught:
        persist.save(classifier, out, report)
    assert "\n" not in str(caught.value) and out.read_bytes() == before
    persist.load(out)
    assert sorted(p.name for p in small_disk.iterdir()) == ["filler", "me.json"]


def test_full_disk_through_the_cli_is_one_line_and_keeps_the_file(small_disk, tmp_path):
    from emotional_avatar.mesh import read_obj, write_obj

    face = tmp_path / "face.obj"
    write_obj(face, read_obj(shared("meshes", "makehuman", "base", "base.obj")))
    out = small_disk / "brow.obj"
    out.write_text("# the user's previous fit\n")
    _fill(small_disk / "filler")
    result = subprocess.run([sys.executable, "-m", "emotional_avatar", "register", "--face", str(face),
                             "--accessory", str(shared("meshes", "makehuman", "accessories", "eyebrow001",
                                                       "eyebrow001.obj")),
                             "--out", str(out), "--no-refine"], cwd=ROOT, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 2, result.stderr[-800:]
    assert "No space left" in _one_error_line(result.stderr)
    assert out.read_text() == "# the user's previous fit\n"


def test_read_only_target_and_folder_are_refused_before_any_work(tmp_path, small_disk, capsys):
    video = str(shared(*SMILE))
    locked = tmp_path / "locked.json"
    locked.write_text(PREVIOUS)
    locked.chmod(0o444)
    assert main(["analyze", "--video", video, "--out", str(locked)]) == 2
    assert "read-only" in _one_error_line(capsys.readouterr().err)
    assert locked.read_text() == PREVIOUS

    (small_disk / "old.json").write_text(PREVIOUS)
    subprocess.run(["mount", "-o", "remount,ro", str(small_disk)], check=True)
    try:
        assert main(["analyze", "--video", video, "--out", str(small_disk / "old.json")]) == 2
        assert "cannot write in" in _one_error_line(capsys.readouterr().err)
    finally:
        subprocess.run(["mount", "-o", "remount,rw", str(small_disk)], check=True)
    assert (small_disk / "old.json").read_text() == PREVIOUS


def test_output_over_an_input_is_refused(tmp_path, capsys):
    """The issue's cases: analyze --out v.mp4 replaced the video; register --out f.obj replaced the face."""
    video = tmp_path / "v.mp4"
    video.write_bytes(shared(*SMILE).read_bytes())
    assert main(["analyze", "--video", str(video), "--out", str(video)]) == 2
    assert "one of the inputs" in _one_error_line(capsys.readouterr().err)
    link = tmp_path / "link.mp4"
    link.symlink_to(video)
    assert main(["analyze", "--video", str(link), "--out", str(tmp_path / "." / "v.mp4")]) == 2
    assert "one of the inputs" in _one_error_line(capsys.readouterr().err)
    assert video.read_bytes() == shared(*SMILE).read_bytes()

    from emotional_avatar.mesh import read_obj, write_obj

    face = tmp_path / "f.obj"
    write_obj(face, read_obj(shared("meshes", "makehuman", "base", "base.obj")))
    before = face.read_bytes()
    accessory = str(shared("meshes", "makehuman", "accessories", "eyebrow001", "eyebrow001.obj"))
    for args in (["--out", str(face)], ["--out", str(tmp_path / "fit.obj"), "--binding", str(face)],
                 ["--out", str(tmp_path / "fit.obj"), "--binding", str(tmp_path / "fit.obj")]):
        assert main(["register", "--face", str(face), "--accessory", accessory, *args]) == 2
        _one_error_line(capsys.readouterr().err)
    assert face.read_bytes() == before and not (tmp_path / "fit.obj").exists()
    with pytest.raises(OutputError, match="one of the inputs"):
        write_text(face, "v 0 0 0\n", inputs=[face])


def test_bad_output_paths_fail_up_front(tmp_path, capsys):
    """A contact sheet into a missing folder printed "wrote ..." and wrote nothing, after the whole analysis."""
    video = str(shared(*SMILE))
    out = tmp_path / "r.json"
    cases = [["--out", str(out), "--contact-sheet", str(tmp_path / "missing" / "s.png")],
             ["--out", str(out), "--contact-sheet", str(tmp_path / "s.txt")],
             ["--out", str(tmp_path / "missing" / "r.json")],
             ["--out", str(tmp_path)],
             ["--out", str(out), "--contact-sheet", str(out)]]
    for args in cases:
        assert main(["analyze", "--video", video, *args]) == 2, args
        _one_error_line(capsys.readouterr().err)
    assert not out.exists()
    photos = shared("faces", "labelled", "faceapi")
    recordings = sum(([f"--{c}", str(photos / f"{c}.jpg")] for c in ("neutral", "happy", "angry", "surprised", "sad")),
                     [])
    for command in (["calibrate", *recordings], ["record", "--expression", "happy", "--video", video],
                    ["bake", "--video", video]):
        assert main([*command, "--out", str(tmp_path / "missing" / "o.blend")]) == 2, command
        assert "does not exist" in _one_error_line(capsys.readouterr().err)


def test_check_output_and_backups(tmp_path):
    target = tmp_path / "a.blend"
    assert check_output(target) == target.resolve()
    with pytest.raises(AvatarError, match="folder"):
        check_output(tmp_path)
    assert keep_backup(target) is None
    target.write_text("original")
    first = keep_backup(target)
    target.write_text("second")
    second = keep_backup(target)
    assert (first.name, second.name) == ("a.blend1", "a.blend2")
    assert first.read_text() == "original" and second.read_text() == "second"


def test_new_files_get_the_usual_permissions_and_keep_an_old_files(tmp_path):
    mask = os.umask(0o22)
    os.umask(mask)
    fresh = tmp_path / "new.json"
    write_text(fresh, "{}")
    assert fresh.stat().st_mode & 0o777 == 0o666 & ~mask
    kept = tmp_path / "kept.json"
    kept.write_text("{}")
    kept.chmod(0o640)
    write_text(kept, "[]")
    assert kept.stat().st_mode & 0o777 == 0o640 and kept.read_text() == "[]"
