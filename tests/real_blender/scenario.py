"""A user's session in a real Blender with a window, driven through its event loop; writes report.json.

Run by ``tests/real_blender/run.sh`` inside the Debian root, under Xvfb:
    blender -p 0 0 W H --python scenario.py -- ZIP SHARED_VIDEO_DIR OUT_DIR

Each step is a generator stage: ``yield seconds`` hands control back to Blender's event loop (a
``bpy.app.timers`` callback resumes it), so modal operators, their window-manager timers and redraws
run exactly as they do for a user. Operators are called with ``INVOKE_DEFAULT`` in the 3D view's
context; the sidebar's Avatar tab is opened with a real mouse click (xdotool), since
``Region.active_panel_category`` is read-only in Blender 4.3. Screenshots are of the X display
(ImageMagick ``import``), cropped to the sidebar.

Everything measured or seen goes into ``OUT_DIR/report.json``, rewritten after every step, so a
failure still leaves what happened before it; the pytest side (``test_real_blender.py``) asserts on it.
"""

from __future__ import annotations

import faulthandler
import json
import os
import subprocess
import sys
import threading
import time
import traceback
from pathlib import Path

import bpy

MODULE = "bl_ext.user_default.emotional_avatar"
ZIP, VIDEOS, OUT = (Path(a) for a in sys.argv[sys.argv.index("--") + 1:][:3])
LIVE_VIDEO = VIDEOS / "sad_to_happy_640x360.mp4"
SHORT_VIDEO = VIDEOS / "smile_neutral_640x360.mp4"
report: dict = {"blender": bpy.app.version_string, "python": sys.version.split()[0], "steps": {}, "errors": []}


# -- helpers ------------------------------------------------------------------------------------------
def save_report() -> None:
    (OUT / "report.json").write_text(json.dumps(report, indent=1, default=str))


def view3d():
    """(window, area, region) of the biggest 3D view's main region."""
    window = bpy.context.window_manager.windows[0]
    areas = [a for a in window.screen.areas if a.type == 'VIEW_3D']
    area = max(areas, key=lambda a: a.width * a.height)
    region = next(r for r in area.regions if r.type == 'WINDOW')
    return window, area, region


def sidebar():
    window, area, _ = view3d()
    return window, area, next(r for r in area.regions if r.type == 'UI')


def op(name: str, *args, **props) -> list[str]:
    """Call ``bpy.ops.<name>`` in the 3D view's context (INVOKE_DEFAULT unless args say otherwise)."""
    window, area, region = view3d()
    category, op_name = name.split(".")
    with bpy.context.temp_override(window=window, area=area, region=region, screen=window.screen):
        return sorted(getattr(getattr(bpy.ops, category), op_name)(*(args or ('INVOKE_DEFAULT',)), **props))


def settings():
    return bpy.context.scene.emotional_avatar


def ext_module(name: str):
    return sys.modules[f"{MODULE}.{name}"]


def modal_operators() -> list[str]:
    """The main window's running modal operators ("stale" for one whose class is gone)."""
    try:
        return [op.bl_idname for op in bpy.context.window_manager.windows[0].modal_operators]
    except (ValueError, RuntimeError, AttributeError):
        return ["stale"]


def our_threads() -> list[str]:
    return sorted(t.name for t in threading.enumerate() if t.name.startswith("emotional-avatar"))


def info_reports() -> list[str]:
    """The operator reports a user sees in the Info editor (copied through its own operators)."""
    window, area, _ = view3d()
    old = area.ui_type
    area.ui_type = 'INFO'
    try:
        region = next(r for r in area.regions if r.type == 'WINDOW')
        with bpy.context.temp_override(window=window, area=area, region=region, screen=window.screen):
            bpy.ops.info.select_all(action='SELECT')
            bpy.ops.info.report_copy()
            bpy.ops.info.select_all(action='DESELECT')
        return [line for line in bpy.context.window_manager.clipboard.splitlines() if line.strip()]
    finally:
        area.ui_type = old


def screenshot(name: str, crop_sidebar: bool = True) -> str:
    """The X display as a PNG in OUT (the sidebar only, by default); returns the file name."""
    path = OUT / f"{name}.png"
    subprocess.run(["import", "-window", "root", str(path)], check=True, timeout=30)
    if crop_sidebar:
        window, _, region = sidebar()
        top = window.height - (region.y + region.height)
        geometry = f"{region.width}x{region.height}+{region.x}+{top}"
        subprocess.run(["convert", str(path), "-crop", geometry, "+repage", str(path)], check=True, timeout=30)
    report.setdefault("screenshots", []).append(path.name)
    return path.name


def click(x: int, y: int) -> None:
    """A real mouse click at window coordinates (origin bottom-left, as Blender's regions give them)."""
    window = bpy.context.window_manager.windows[0]
    subprocess.run(["xdotool", "mousemove", str(x), str(window.height - y), "click", "1"], check=True, timeout=10)


def mouse_away() -> None:
    """The pointer to the window's bottom-left corner (after Blender took the click: it reads the
    pointer's last position), since a hovered panel header is highlighted and hides its grip."""
    window = bpy.context.window_manager.windows[0]
    subprocess.run(["xdotool", "mousemove", "5", str(window.height - 5)], check=True, timeout=10)


PANELS = ("Emotional Avatar", "Capture Source", "Calibration", "Live", "Bake")   # the sidebar's top-level order


def panel_header_rows() -> list[int]:
    """Rows (from the sidebar's top) of the top-level panel headers, found by their drag grips.

    Only top-level panels draw the grip (two rows of four dots near the right edge), so its rows mark
    the headers of ``PANELS`` in order; sub-panels (Accessories, Templates) have none.
    """
    import numpy as np

    name = screenshot("_probe")
    report["screenshots"].remove(name)
    image = bpy.data.images.load(str(OUT / name))
    width, height = image.size
    pixels = np.array(image.pixels[:], dtype=np.float32).reshape(height, width, 4)[::-1, :, :3].mean(axis=2)
    bpy.data.images.remove(image)
    (OUT / name).unlink()
    band = pixels[:, width - 60:width - 25] > 0.45               # the grip sits left of the tab strip

    def dots(y):                  # a grip row: four single bright pixels 3 px apart, nothing else
        xs = np.nonzero(band[y])[0]
        return len(xs) == 4 and bool(np.all(np.diff(xs) == 3))
    return [y + 2 for y in range(height - 3)
            if dots(y) and dots(y + 3) and not band[y + 1].any() and not band[y + 2].any()]


def panel_class(label: str):
    return next(c for c in bpy.types.Panel.__subclasses__()
                if c.bl_label == label and getattr(c, "bl_category", "") == "Avatar")


def panel_is_open(label: str):
    """Whether the sidebar draws the panel's body (``draw`` runs only for an open panel)."""
    cls, calls = panel_class(label), []
    original = cls.draw
    cls.draw = lambda self, context: (calls.append(1), original(self, context))[1]
    try:
        sidebar()[2].tag_redraw()
        yield 0.5
    finally:
        cls.draw = original
    return bool(calls)


def stable_header_rows():
    """Header rows once two probes agree (an opening or closing panel slides for a moment)."""
    rows = panel_header_rows()
    for _ in range(10):
        yield 0.3
        again = panel_header_rows()
        if again == rows:
            return rows
        rows = again
    raise RuntimeError(f"the sidebar did not settle: {rows}")


def set_panel_open(label: str, want_open: bool):
    """Open or close a top-level panel with a real click on its header, and check that it did."""
    for _ in range(3):
        if (yield from panel_is_open(label)) == want_open:
            return
        rows = yield from stable_header_rows()      # in PANELS' order; the last may be below the fold
        if not PANELS.index(label) < len(rows) <= len(PANELS):
            raise RuntimeError(f"'{label}': found {len(rows)} panel headers ({rows}) for {len(PANELS)} panels")
        _, _, region = sidebar()
        click(region.x + 60, region.y + region.height - rows[PANELS.index(label)])
        yield 0.5
        mouse_away()
        yield 0.5
    raise RuntimeError(f"the '{label}' panel did not {'open' if want_open else 'close'}")


class RedrawCounter:
    """Counts draws of the 3D view's main region, its sidebar and the Properties and Outliner editors."""

    SPACES = {"view3d": (bpy.types.SpaceView3D, 'WINDOW'), "sidebar": (bpy.types.SpaceView3D, 'UI'),
              "properties": (bpy.types.SpaceProperties, 'WINDOW'), "outliner": (bpy.types.SpaceOutliner, 'WINDOW')}

    def __init__(self):
        self.counts = dict.fromkeys(self.SPACES, 0)
        self.handles = []
        for key, (space, region) in self.SPACES.items():
            self.handles.append((space, region, space.draw_handler_add(self._count, (key,), region, 'POST_PIXEL')))

    def _count(self, key):
        self.counts[key] += 1

    def take(self) -> dict:
        counts, self.counts = self.counts, dict.fromkeys(self.SPACES, 0)
        return counts

    def remove(self):
        for space, region, handle in self.handles:
            space.draw_handler_remove(handle, region)


class LoopGaps:
    """Time between passes of Blender's event loop (a timer that asks to run again at once): how long
    the UI is unresponsive at a stretch, redraws and depsgraph evaluation included."""

    def __init__(self):
        self.gaps, self.running, self.last = [], True, time.perf_counter()
        bpy.app.timers.register(self._tick, first_interval=0.0)

    def _tick(self):
        now = time.perf_counter()
        self.gaps.append(now - self.last)
        self.last = now
        return 0.0 if self.running else None

    def stop(self) -> dict:
        self.running = False
        return {"median": 1000 * percentile(self.gaps, 0.5), "p95": 1000 * percentile(self.gaps, 0.95),
                "max": 1000 * max(self.gaps, default=0.0)}


def percentile(values, q: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))] if values else float("nan")


# -- the scenario -------------------------------------------------------------------------------------
def step_install():
    t0 = time.perf_counter()
    result = op("extensions.package_install_files", 'EXEC_DEFAULT', filepath=str(ZIP), repo="user_default",
                enable_on_install=True)
    yield 0.5
    import scipy, sklearn, cv2, joblib  # noqa: E401  from the extension's own wheels, nowhere else
    site = Path(bpy.utils.user_resource('EXTENSIONS')) / ".local"
    report["steps"]["install"] = {
        "result": result, "seconds": time.perf_counter() - t0,
        "enabled": MODULE in bpy.context.preferences.addons,
        "modules": {m.__name__: m.__file__ for m in (scipy, sklearn, cv2, joblib, sys.modules.get("cloudpickle"))
                    if m is not None},
        "site": str(site)}


def step_open_tab():
    """Show the sidebar and click its tabs until the Avatar one is active."""
    window, area, _ = view3d()
    area.spaces.active.show_region_ui = True
    for obj in list(bpy.data.objects):           # the startup cube, camera and light: out of the way
        bpy.data.objects.remove(obj)
    yield 0.5
    _, _, region = sidebar()
    tab_x = region.x + region.width - 10         # the tab strip is at the sidebar's right edge
    clicked = []
    for y in range(region.y + region.height - 15, region.y + 40, -12):
        if region.active_panel_category == "Avatar":
            break
        click(tab_x, y)
        clicked.append(y)
        yield 0.25
        _, _, region = sidebar()
    report["steps"]["tab"] = {"category": region.active_panel_category, "clicks": len(clicked),
                              "sidebar": [region.width, region.height]}
    screenshot("01_installed")


def step_avatar():
    timings = {}
    for name in ("avatar.add_default_avatar", "avatar.setup_avatar", "avatar.add_default_accessories"):
        t0 = time.perf_counter()
        timings[name] = {"result": op(name)}
        yield 0.2
        timings[name]["seconds"] = time.perf_counter() - t0
        if name == "avatar.add_default_accessories":      # the head stays the active avatar
            head = bpy.data.objects["Avatar Head"]
            for obj in bpy.context.selected_objects:
                obj.select_set(False)
            head.select_set(True)
            bpy.context.view_layer.objects.active = head
    t0 = time.perf_counter()
    timings["avatar.apply_templates"] = {"result": op("avatar.apply_templates", 'EXEC_DEFAULT'),
                                         "seconds": time.perf_counter() - t0}
    yield 0.2
    head = bpy.data.objects["Avatar Head"]
    op("view3d.view_axis", type='FRONT')
    op("view3d.view_selected")
    report["steps"]["avatar"] = {
        "timings": timings, "objects": sorted(o.name for o in bpy.data.objects),
        "keys": sorted(k.name for k in head.data.shape_keys.key_blocks) if head.data.shape_keys else [],
        "rigged": "emotional_avatar_rig" in head}
    yield 1.0
    screenshot("02_avatar")


def _sample_live(seconds: float, counter: RedrawCounter):
    """Let live mode run ``seconds``; the panel's figures, main-thread tick times, redraws per second."""
    live = ext_module("operators.live")
    run = live.active_run()
    applied0, ticks0 = run.applied, run.ticks
    run.latencies.clear(), run.tick_seconds.clear()
    counter.take()
    gaps = LoopGaps()
    t0 = time.perf_counter()
    panel = []
    while time.perf_counter() - t0 < seconds and live.active_run() is run:
        yield 1.0
        panel.append([round(settings().live_fps, 1), round(settings().live_latency_ms, 1), settings().live_label])
    elapsed = time.perf_counter() - t0
    redraws = counter.take()
    return {
        "loop_gap_ms": gaps.stop(),
        "seconds": elapsed, "applied": run.applied - applied0, "ticks": run.ticks - ticks0,
        "fps": (run.applied - applied0) / elapsed,
        "latency_ms": {"median": 1000 * percentile(run.latencies, 0.5), "p95": 1000 * percentile(run.latencies, 0.95)},
        "tick_ms": {"median": 1000 * percentile(run.tick_seconds, 0.5), "p95": 1000 * percentile(run.tick_seconds, 0.95),
                    "max": 1000 * max(run.tick_seconds, default=0.0)},
        "redraws_per_s": {k: v / elapsed for k, v in redraws.items()},
        "panel": panel, "labels": sorted({p[2] for p in panel if p[2]})}


def step_live():
    s = settings()
    s.source_kind, s.video_path, s.loop_video = 'VIDEO', str(LIVE_VIDEO), True
    counter = RedrawCounter()
    started = op("avatar.live")
    out = {"started": started, "threads": None}
    yield 2.0                                      # the models load on the worker
    out["threads"] = our_threads()
    out["visible"] = yield from _sample_live(20.0, counter)
    screenshot("03_live")
    screenshot("03_live_window", crop_sidebar=False)
    result = op("avatar.live_view", 'EXEC_DEFAULT', shading='SOLID')      # Live View: framed, viewport colours
    yield 3.0
    sample = yield from _sample_live(10.0, counter)
    sample.update(result=result, redraw_ms=settings().live_redraw_ms, shading=view3d()[1].spaces.active.shading.type)
    out["live_view_solid"] = sample
    screenshot("03_live_view_solid")
    screenshot("03_live_view_solid_window", crop_sidebar=False)
    try:                                           # with the templates: refused where no GPU draws
        out["live_view_material"] = {"result": op("avatar.live_view", 'EXEC_DEFAULT', shading='MATERIAL')}
    except RuntimeError as exc:
        out["live_view_material"] = {"refused": str(exc)}
    out["live_view_material"]["shading"] = view3d()[1].spaces.active.shading.type
    out["renderer"] = __import__("gpu").platform.renderer_get()
    op("avatar.live_view", 'EXEC_DEFAULT', shading='SOLID')
    window, area, _ = view3d()
    area.ui_type = 'TEXT_EDITOR'                   # the 3D view hidden: what the viewport costs
    out["hidden"] = yield from _sample_live(10.0, counter)
    area.ui_type = 'VIEW_3D'
    yield 1.0
    head = bpy.data.objects["Avatar Head"]
    out["values_while_live"] = {k.name: k.value for k in head.data.shape_keys.key_blocks if k.name.startswith("EA ")}
    out["turn_drivers"] = {"control": _driven(_head_turn(head)), "head": _driven(head)}     # the neck-bending turn
    out["stopped"] = op("avatar.live_stop")
    yield 0.5
    out["running_after"] = ext_module("operators.live").active_run() is not None
    out["threads_after"] = our_threads()
    out["values_after"] = {k.name: k.value for k in head.data.shape_keys.key_blocks if k.name.startswith("EA ")}
    counter.remove()
    report["steps"]["live"] = out


SOAK_SECONDS = float(os.environ.get("EA_SOAK_SECONDS", "0"))     # a long live run (run.sh passes it through)
SOAK_SAMPLE = 15.0                                                # s between resource samples


def process_resources() -> dict:
    """What a leak would grow: resident memory, OS threads, open file descriptors, Blender data and handlers."""
    status = dict(line.split(":", 1) for line in Path("/proc/self/status").read_text().splitlines() if ":" in line)
    handlers = sum(len(getattr(bpy.app.handlers, name)) for name in dir(bpy.app.handlers)
                   if isinstance(getattr(bpy.app.handlers, name), list))
    return {"rss_mb": int(status["VmRSS"].split()[0]) / 1024, "os_threads": int(status["Threads"]),
            "fds": len(os.listdir("/proc/self/fd")), "python_threads": threading.active_count(),
            "images": len(bpy.data.images), "actions": len(bpy.data.actions), "handlers": handlers}


def step_soak():
    """``EA_SOAK_SECONDS`` of live mode in the visible 3D view, sampling the process's resources."""
    if SOAK_SECONDS <= 0:
        return
    live = ext_module("operators.live")
    s = settings()
    s.source_kind, s.video_path, s.loop_video = 'VIDEO', str(LIVE_VIDEO), True
    out = {"seconds": SOAK_SECONDS, "started": op("avatar.live"), "samples": []}
    t0 = time.perf_counter()
    applied = 0
    while time.perf_counter() - t0 < SOAK_SECONDS and live.active_run() is not None:
        yield SOAK_SAMPLE
        run = live.active_run()
        applied = run.applied if run is not None else applied
        out["samples"].append({"t": round(time.perf_counter() - t0, 1), "applied": applied, **process_resources()})
        save_report()
    out["stopped"] = op("avatar.live_stop") if live.active_run() is not None else ["ended early"]
    yield 1.0
    out["after"] = process_resources()
    out["threads_after"] = our_threads()
    report["steps"]["soak"] = out


def step_webcam_missing():
    s = settings()
    s.source_kind, s.camera_index = 'CAMERA', 0
    started = op("avatar.live")
    live = ext_module("operators.live")
    run = live.active_run()
    t0 = time.perf_counter()
    while live.active_run() is not None and time.perf_counter() - t0 < 20:
        yield 0.25
    run_report = run.last_report if run is not None else None
    yield 0.5
    screenshot("04_no_camera")
    report["steps"]["webcam_missing"] = {"started": started, "seconds": time.perf_counter() - t0,
                                         "running": live.active_run() is not None,
                                         "message": settings().live_message, "report": run_report,
                                         "threads_after": our_threads()}
    s.source_kind = 'VIDEO'


def step_calibrate():
    s = settings()
    s.source_kind, s.video_path = 'VIDEO', str(SHORT_VIDEO)
    s.calibration_frames, s.calibration_countdown = 6, 0.3     # in video time: neutral 9-14, smile 24-29
    s.calibration_classes = (True, True, False, False, False)      # the video shows neutral, then a smile
    s.calibration_takes = 1            # one neutral stretch only: two takes in rounds would ask it twice
    s.calibration_path = str(OUT / "calibration.json")
    yield from set_panel_open("Calibration", True)
    t0 = time.perf_counter()
    started = op("avatar.calibrate")
    calibrate = ext_module("operators.calibrate")
    stages, shot = [], False
    while calibrate.active_calibration() is not None and time.perf_counter() - t0 < 180:
        yield 0.2
        if not stages or stages[-1] != s.calibration_stage:
            stages.append(s.calibration_stage)
        if not shot and s.calibration_stage in ("countdown", "recording", "training"):
            screenshot("05_calibrating")
            shot = True
    sidebar()[2].tag_redraw()
    yield 1.0                          # the panel grows to hold the report: let its slide finish
    screenshot("06_calibrated")
    report["steps"]["calibrate"] = {
        "panel_open": (yield from panel_is_open("Calibration")),
        "started": started, "seconds": time.perf_counter() - t0, "stages": stages,
        "accuracy": s.calibration_accuracy, "report": json.loads(s.calibration_report or "{}"),
        "file": s.calibration_path, "file_exists": Path(s.calibration_path).is_file(), "threads_after": our_threads(),
        "with_network": s.calibration_network,
        "trained_on_network": Path(s.calibration_path).is_file()
        and "appearance" in json.loads(Path(s.calibration_path).read_text())}
    s.calibration_path = ""          # the bakes below use the person-independent network


def _head_turn(head):
    """The head-turn empty Avatar Set-up made (operators/head_turn.py), or None."""
    return next((c for c in head.children if c.type == 'EMPTY' and "emotional_avatar_head_turn" in c), None)


def _driven(obj):
    anim = obj.animation_data if obj is not None else None
    return sorted(f"{d.data_path}[{d.array_index}]" for d in anim.drivers) if anim is not None else []


def _transform_keys(obj):
    """Key counts of ``obj``'s own transform curves (Blender 4.3: ``action.fcurves``)."""
    action = obj.animation_data.action if obj is not None and obj.animation_data else None
    return {f"{fc.data_path}[{fc.array_index}]": len(fc.keyframe_points) for fc in action.fcurves
            if fc.data_path in ("location", "rotation_quaternion", "rotation_euler")} if action else {}


def _keys(head):
    action = head.data.shape_keys.animation_data.action if head.data.shape_keys.animation_data else None
    if action is None:
        return {}
    return {fc.data_path: len(fc.keyframe_points) for fc in action.fcurves}


def step_bake():
    head = bpy.data.objects["Avatar Head"]
    s = settings()
    s.video_path = str(LIVE_VIDEO)
    bake = ext_module("operators.bake")
    yield from set_panel_open("Calibration", False)      # the Bake panel then fits below
    yield from set_panel_open("Bake", True)
    t0 = time.perf_counter()
    started = op("avatar.bake_video")              # no filepath: the scene's video, as the issue asks
    progress, shot = [], False
    while bake.active_bake() is not None and time.perf_counter() - t0 < 300:
        yield 0.5
        progress.append(s.bake_frames_done)
        if not shot and s.bake_frames_done > 50:
            screenshot("07_baking")
            shot = True
    seconds = time.perf_counter() - t0
    yield 0.5
    keys = _keys(head)
    screenshot("08_baked")
    out = {"started": started, "seconds": seconds, "progress": progress, "message": s.bake_message,
           "panel_open": (yield from panel_is_open("Bake")),
           "total": s.bake_frames_total, "keys": keys, "threads_after": our_threads(),
           "turn_keys": {"control": _transform_keys(_head_turn(head)), "head": _transform_keys(head)}}

    # a second bake, cancelled half-way: nothing written
    t0 = time.perf_counter()
    out["second_started"] = op("avatar.bake_video", filepath=str(LIVE_VIDEO), frame_start=1000)
    while bake.active_bake() is not None and s.bake_frames_done < 40 and time.perf_counter() - t0 < 120:
        yield 0.2
    out["cancel_at"] = s.bake_frames_done
    out["cancel"] = op("avatar.bake_cancel")
    yield 0.5
    out["after_cancel"] = {"running": bake.active_bake() is not None, "message": s.bake_message,
                           "keys": _keys(head), "threads": our_threads()}
    report["steps"]["bake"] = out


def step_save():
    path = OUT / "scene.blend"
    result = op("wm.save_as_mainfile", 'EXEC_DEFAULT', filepath=str(path))
    yield 0.5
    head = bpy.data.objects["Avatar Head"]
    report["steps"]["save"] = {"result": result, "file": str(path), "keys": _keys(head)}


def step_disable_while_live():
    s = settings()
    s.source_kind, s.video_path, s.calibration_path = 'VIDEO', str(LIVE_VIDEO), ""
    started = op("avatar.live")
    yield 1.0                                    # the models may still be loading: the hard case
    applied = ext_module("operators.live").active_run().applied
    import addon_utils

    addon_utils.disable(MODULE, default_set=True)
    yield 1.0
    disabled = {"enabled": MODULE in bpy.context.preferences.addons, "threads": our_threads(),
                "panel": hasattr(bpy.types, "VIEW3D_PT_emotional_avatar"), "modal_operators": modal_operators()}
    addon_utils.enable(MODULE, default_set=True)
    yield 1.0
    reenabled = {"enabled": MODULE in bpy.context.preferences.addons,
                 "panel": hasattr(bpy.types, "VIEW3D_PT_emotional_avatar"),
                 "live_running": bpy.context.scene.emotional_avatar.live_running}
    screenshot("09_reenabled")
    again = {"started": op("avatar.live")}                  # the re-enabled extension runs live mode again
    yield 4.0
    run = ext_module("operators.live").active_run()
    again["applied"] = run.applied if run is not None else 0
    again["stopped"] = op("avatar.live_stop") if run is not None else []
    yield 0.5
    again["threads_after"] = our_threads()
    report["steps"]["disable_while_live"] = {"started": started, "applied_before": applied, "disabled": disabled,
                                             "reenabled": reenabled, "live_again": again}


def step_reports():
    report["info_reports"] = info_reports()
    yield 0.1


def step_quit_while_live():
    """Last: live mode running when the user quits Blender (the runner quits after this step)."""
    s = settings()
    s.source_kind, s.video_path, s.calibration_path = 'VIDEO', str(LIVE_VIDEO), ""
    report["steps"]["quit_while_live"] = {"started": op("avatar.live")}
    yield 3.0
    run = ext_module("operators.live").active_run()
    report["steps"]["quit_while_live"]["applied"] = run.applied if run is not None else 0


STEPS = [step_install, step_open_tab, step_avatar, step_live, step_soak, step_webcam_missing, step_calibrate, step_bake,
         step_save, step_disable_while_live, step_reports, step_quit_while_live]


def scenario():
    for step in STEPS:
        t0 = time.perf_counter()
        try:
            yield from step()
        except Exception:  # noqa: BLE001 - record and go on: later steps may still tell something
            report["errors"].append({"step": step.__name__, "traceback": traceback.format_exc()})
        report.setdefault("step_seconds", {})[step.__name__] = time.perf_counter() - t0
        save_report()
    report["finished"] = True
    save_report()


_runner = scenario()


def _tick():
    try:
        return next(_runner)
    except StopIteration:
        bpy.ops.wm.quit_blender()
    except Exception:  # noqa: BLE001
        report["errors"].append({"step": "runner", "traceback": traceback.format_exc()})
        save_report()
        bpy.ops.wm.quit_blender()
    return None


OUT.mkdir(parents=True, exist_ok=True)
faulthandler.enable()             # a crash of Blender's C code prints the Python line that led to it
save_report()
bpy.app.timers.register(_tick, first_interval=2.0)
