"""The extension as users get it: the built zip in Debian's Blender 4.3 with a window, through its UI.

``run.sh`` installs the zip into a fresh user folder of a real Blender under Xvfb (inside a Debian 13
root that ``scripts/real_blender/make_root.sh`` builds once and caches), drives a user's session
through the event loop (``scenario.py``), and reopens the saved file in a second Blender process.
These tests read what it recorded. Needs root; run once per CI run (not per bpy module).
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
OUT = ROOT / "build" / "real_blender"
FACE_KEYS = ("EA happy", "EA angry", "EA surprised", "EA sad")


@pytest.fixture(scope="module")
def session():
    """Run the scenario once (about 2-3 min); the zip is the one scripts/test.sh built."""
    zips = sorted((ROOT / "build" / "extension").glob("emotional_avatar-*-linux_x64.zip"))
    assert zips, "no built zip: run scripts/build_extension.py --platform linux-x64 first"
    assert os.geteuid() == 0, "the real-Blender test needs root (debootstrap, chroot, mount), as CI has"
    result = subprocess.run(["bash", str(HERE / "run.sh"), str(zips[-1]), str(OUT)],
                            capture_output=True, text=True, timeout=2400)
    print(result.stdout[-4000:], result.stderr[-4000:])
    report_file = OUT / "report.json"
    assert report_file.is_file(), result.stdout[-3000:] + result.stderr[-3000:]
    report = json.loads(report_file.read_text())
    reopen = OUT / "reopen.json"
    report["reopen"] = json.loads(reopen.read_text()) if reopen.is_file() else None
    report["exit_code"] = result.returncode
    return report


def test_the_session_ran_to_its_end_without_errors(session):
    assert session["errors"] == [], "\n".join(e["traceback"] for e in session["errors"])
    assert session.get("finished") and session["exit_code"] == 0
    assert session["blender"].startswith("4.3")


def test_the_zip_installs_and_its_packages_come_from_its_own_wheels(session):
    install = session["steps"]["install"]
    assert install["result"] == ["FINISHED"] and install["enabled"]
    site = install["site"]
    for name in ("scipy", "sklearn", "cv2", "joblib", "cloudpickle"):
        assert install["modules"][name].startswith(site), (name, install["modules"][name])


def test_a_real_click_opens_the_avatar_tab(session):
    assert session["steps"]["tab"]["category"] == "Avatar"


def test_avatar_setup_accessories_and_templates(session):
    avatar = session["steps"]["avatar"]
    assert all(t["result"] == ["FINISHED"] for t in avatar["timings"].values()), avatar["timings"]
    assert avatar["rigged"] and set(FACE_KEYS) <= set(avatar["keys"])
    objects = set(avatar["objects"])          # Add Default Accessories' defaults: no beard, no moustache
    assert {"Avatar Head Topknot", "Avatar Head Eyebrows", "EA Head Turn"} <= objects
    assert not {"Avatar Head Beard", "Avatar Head Moustache"} & objects


def test_live_mode_runs_through_the_real_timer_and_stops_clean(session):
    live = session["steps"]["live"]
    assert live["started"] == ["RUNNING_MODAL"] and "emotional-avatar-live" in live["threads"]
    visible, hidden = live["visible"], live["hidden"]
    assert visible["seconds"] >= 20 and visible["applied"] >= 5         # software GL: 1-2 redraws a second
    assert hidden["applied"] >= 30 and hidden["fps"] > visible["fps"]   # the viewport's redraw is the cost
    # the panel showed figures and the sad-to-happy video's two expressions
    assert any(fps > 0 and latency > 0 for fps, latency, _ in visible["panel"])
    labels = {label.split(" ")[0] for label in visible["labels"] + hidden["labels"]}
    assert {"sad", "happy"} <= labels
    assert hidden["redraws_per_s"]["view3d"] == 0                    # nothing draws the hidden view
    assert any(abs(v) > 0.05 for k, v in live["values_while_live"].items() if k in FACE_KEYS)
    assert live["stopped"] == ["FINISHED"] and not live["running_after"] and live["threads_after"] == []
    # the head turns through the "EA Head Turn" empty's rotation (the neck bends), driven; the object is not
    turn = live["turn_drivers"]
    assert turn["control"] == [f"rotation_quaternion[{i}]" for i in range(4)] and turn["head"] == [], turn
    assert all(v == 0 for v in live["values_after"].values())        # back to neutral


def test_live_mode_redraws_only_what_changed(session):
    """Per frame, only the viewport redraws; the sidebar and the Properties editor at the panel's rate.

    Key values are written in bulk without notifiers (operators/adapters/live_avatar.py KeyValues); the head's pose and
    the templates' mix go through drivers while live (operators/live_channels.py). What is left is the
    panel's own refresh (5 a second: the fps, latency and label properties) and the preview image.
    """
    live = session["steps"]["live"]
    for view in ("visible", "hidden"):
        sample, rate = live[view], live[view]["redraws_per_s"]
        assert rate["view3d"] <= 1.2 * sample["fps"] + 1.0, (view, sample)
        assert rate["outliner"] < 1.0, (view, rate)                  # nothing of its content changes
        assert rate["properties"] <= 6.0, (view, rate)               # the panel's refresh rate at most
    visible = live["visible"]["redraws_per_s"]
    assert 0 < visible["view3d"] and visible["sidebar"] <= visible["view3d"] + 6.0


def test_live_view_frames_the_face_and_reports_its_redraw_cost(session):
    live = session["steps"]["live"]
    solid, material = live["live_view_solid"], live["live_view_material"]
    assert solid["result"] == ["FINISHED"] and solid["shading"] == 'SOLID' and solid["applied"] >= 3
    assert 0 < solid["redraw_ms"]                                      # what the panel shows
    # Xvfb draws with llvmpipe: Material Preview froze the window ~2.5 min there, so it is refused, saying why
    assert "llvmpipe" in live["renderer"]
    assert "Material Preview needs a GPU" in material["refused"] and material["shading"] == 'SOLID'



def test_a_missing_webcam_gives_a_clear_message(session):
    missing = session["steps"]["webcam_missing"]
    assert not missing["running"] and missing["threads_after"] == []
    level, text = missing["report"]
    assert level == "ERROR" and "camera 0 could not be opened" in text
    assert "camera 0 could not be opened" in missing["message"]
    assert text in session["info_reports"]                          # what the user reads in Info


def test_the_calibration_wizard_learns_the_sample_video(session):
    calibration = session["steps"]["calibrate"]
    assert calibration["started"] == ["RUNNING_MODAL"] and calibration["file_exists"]
    assert calibration["panel_open"]                   # opened by a real click on its header
    assert calibration["stages"][-1] == "done"          # recording a video's frames is quicker than a poll
    assert calibration["report"]["classes"] == ["neutral", "happy"]
    assert calibration["accuracy"] >= 0.9, calibration["report"]
    assert calibration["threads_after"] == []
    # the panel's default: the expression network is trained on too, from the zip's own model files
    assert calibration["with_network"] and calibration["trained_on_network"]


def test_modal_bake_keys_every_frame_and_a_cancelled_one_writes_nothing(session):
    bake = session["steps"]["bake"]
    assert bake["started"] == ["RUNNING_MODAL"]                      # no filepath: the scene's video
    assert bake["panel_open"]
    assert bake["total"] == 472 and bake["message"].startswith("Baked 472 frames")
    progress = [p for p in bake["progress"] if p]
    assert len(set(progress)) >= 3 and progress == sorted(progress)   # the panel's progress moved forward
    for key in FACE_KEYS:
        assert bake["keys"][f'key_blocks["{key}"].value'] >= 400
    assert bake["threads_after"] == []
    turn = bake["turn_keys"]                       # the turn is keyed on the head-turn empty, not the object
    assert sorted(turn["control"]) == [f"rotation_quaternion[{i}]" for i in range(4)] and turn["head"] == {}, turn
    assert max(turn["control"].values()) >= 10, turn
    assert bake["second_started"] == ["RUNNING_MODAL"] and bake["cancel"] == ["FINISHED"]
    after = bake["after_cancel"]
    assert not after["running"] and after["keys"] == bake["keys"] and after["threads"] == []
    assert "nothing was written" in after["message"]


def test_the_saved_file_reopens_with_its_keys_in_a_new_blender(session):
    saved, reopened = session["steps"]["save"], session["reopen"]
    assert saved["result"] == ["FINISHED"] and saved["keys"] == session["steps"]["bake"]["keys"]
    assert reopened is not None and reopened["enabled"] and reopened["settings"]
    assert reopened["keys"] == saved["keys"]


def test_disabling_the_extension_during_live_mode_stops_it_cleanly(session):
    step = session["steps"]["disable_while_live"]
    assert step["started"] == ["RUNNING_MODAL"]            # disabled 1 s in: the models may still be loading
    # the stopped operator's window handler is gone before its class could be needed again (a stale one
    # crashed Blender 4.3 when live mode started after re-enabling)
    assert step["disabled"] == {"enabled": False, "threads": [], "panel": False, "modal_operators": []}
    assert step["reenabled"] == {"enabled": True, "panel": True, "live_running": False}
    again = step["live_again"]
    assert again["started"] == ["RUNNING_MODAL"] and again["applied"] >= 1
    assert again["stopped"] == ["FINISHED"] and again["threads_after"] == []


def test_quitting_blender_during_live_mode_exits_cleanly(session):
    step = session["steps"]["quit_while_live"]
    assert step["started"] == ["RUNNING_MODAL"] and step["applied"] >= 1
    assert session["exit_code"] == 0                     # no crash and no hang at exit (run.sh's timeout)


def test_screenshots_of_the_sidebar_in_each_state(session):
    shots = set(session["screenshots"])
    assert {"01_installed.png", "02_avatar.png", "03_live.png", "03_live_view_solid.png",
            "07_baking.png", "08_baked.png"} <= shots
    for name in shots:
        assert (OUT / name).stat().st_size > 10_000


def test_a_long_live_run_keeps_memory_threads_and_handles_flat(session):
    """Only when the scenario ran its soak (``EA_SOAK_SECONDS``, bench/real_blender_soak.py); else it says so."""
    soak = session["steps"].get("soak")
    if soak is None:
        pytest.skip("no soak in this run (EA_SOAK_SECONDS unset): bench/real_blender_soak.py runs one")
    samples = soak["samples"]
    assert len(samples) >= 4 and samples[-1]["applied"] > samples[0]["applied"]
    settled = [x for x in samples if x["t"] >= 60.0] or samples[1:]       # the first minute warms caches
    rss = [x["rss_mb"] for x in settled]
    assert max(rss) - rss[0] < 40, rss                                     # MB over the run after warm-up
    for name in ("os_threads", "fds", "python_threads", "images", "actions", "handlers"):
        values = {x[name] for x in settled}
        assert len(values) == 1, (name, sorted(values))
    assert soak["threads_after"] == []
