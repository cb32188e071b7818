"""The running jobs' status in the scene's settings, for the panels: live mode's frame rate, latency, label
and probabilities; a modal bake's progress."""

from __future__ import annotations

import bpy


def publish_status(run, settings, result) -> None:
    """Live mode's status for the panel from ``run`` (a LiveRun) and its newest ``result`` (a few times a
    second: property writes redraw the sidebar)."""
    times = run.applied_at
    if len(times) > 1:
        settings.live_fps = (len(times) - 1) / max(times[-1] - times[0], 1e-6)
    if run.latencies:
        settings.live_latency_ms = 1000.0 * sorted(run.latencies)[len(run.latencies) // 2]
    if run.redraws is not None:
        settings.live_redraw_ms = 1000.0 * run.redraws.median()
    if result is not None:
        analysis = result.analysis
        settings.live_label = result.drive.label or ("no face" if not result.drive.face_found else "")
        if result.drive.face_found and result.analysis.low_confidence:
            settings.live_label += " (face partly hidden: holding)"
        settings.live_probabilities = tuple(float(v) for v in analysis.filtered)
        # the worker's count, carried by its result (the analyzer itself is the worker's)
        settings.live_neutral_adapted = -1 if analysis.adapted is None else analysis.adapted
        settings.live_message = ""
    for window in bpy.context.window_manager.windows:        # the panel and the preview, not the viewport:
        for area in window.screen.areas:                      # the mesh's depsgraph update redraws that
            if area.type == 'IMAGE_EDITOR':
                area.tag_redraw()
            elif area.type == 'VIEW_3D':
                for region in area.regions:
                    if region.type == 'UI':
                        region.tag_redraw()


def publish_progress(run) -> None:
    """A modal bake's progress (``run``, a BakeRun) for the panel and the status bar (every tick: a few
    properties, cheap)."""
    settings = run.panel_settings()
    if settings is None:
        return
    settings.bake_running = True
    settings.bake_frames_done, settings.bake_frames_total = run.done, run.total
    settings.bake_progress = min(run.done / run.total, 1.0)
    settings.bake_message = "analyzing the video..." if run.done else "loading the models..."
    try:
        bpy.context.window_manager.progress_update(run.done)
        for window in bpy.context.window_manager.windows:
            for area in window.screen.areas:
                if area.type == 'VIEW_3D':
                    area.tag_redraw()
    except AttributeError:                # no window manager (exit)
        pass


def baked_text(report, analyzer=None) -> str:
    """The report line of a finished bake (the same from both paths); with the neutral adapted, on how many frames."""
    text = f"Baked {report.frames} frames ({report.faces} with a face) at {report.fps:.0f} frames/s"
    if getattr(analyzer, "adapt_neutral", False):
        adaptation = analyzer.adaptation          # None until the first face
        text += f"; the neutral adapted on {adaptation.frames if adaptation is not None else 0} frames"
    return text
