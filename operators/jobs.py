"""Batch jobs for the command line (no UI): bake a video onto an avatar, headless."""

from __future__ import annotations

from pathlib import Path

import bpy

from ..emotional_avatar.animation.defaults import expression_library
from ..emotional_avatar.capture import open_source
from ..emotional_avatar.errors import InvalidInputError
from ..emotional_avatar.files import atomic_path, check_outputs, keep_backup
from ..emotional_avatar.templates import DEFAULT_FOR_EMOTION, builtin_template
from ..properties import landmark_crop_shifts, network_every
from .adapters.accessories import add_default_accessories
from .adapters.bake_writer import bake_video
from .adapters.contact_sheet import render_contact_sheet
from .adapters.preview import add_camera_and_lights, configure_render
from .adapters.rig import RIG_PROP
from .adapters.rig_setup import compute_setup, write_setup
from .adapters.template_graph import apply_templates
from .adapters.avatar import add_default_avatar


def _find_avatar(name: str | None) -> bpy.types.Object:
    if name:
        obj = bpy.data.objects.get(name)
        if obj is None:
            raise InvalidInputError(f"no object named '{name}' in the file")
        return obj
    rigged = [o for o in bpy.data.objects if RIG_PROP in o]
    if len(rigged) != 1:
        raise InvalidInputError(f"{len(rigged)} set-up avatars in the file: name one with --object")
    return rigged[0]


def default_scene(accessories: bool = True) -> bpy.types.Object:
    """A new scene with the default avatar (and its default accessories), set up."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    head = add_default_avatar(bpy.context.scene.collection)
    if accessories:
        add_default_accessories(head)
    library = expression_library()
    rig, basis, offsets, mesh, notes = compute_setup(head, library)
    write_setup(head, rig, basis, offsets, mesh)
    for level, note in notes:              # the default avatar folds nothing; said if that ever changes
        print(f"Emotional Avatar ({level.lower()}): {note}")
    return head


def _match_frame_rate(scene: bpy.types.Scene, fps: float | None) -> None:
    """A new scene takes the video's rate (29.97 -> 30/1.001), so each video frame is one scene frame."""
    if not fps:
        return
    whole = round(fps)
    base = whole / fps
    scene.render.fps, scene.render.fps_base = (whole, base) if abs(base - 1.001) < 5e-4 else (whole, 1.0)


def bake_onto(obj: bpy.types.Object, video: Path, calibration: Path | None = None, settings=None,
              frame_start: int = 1, match_rate: bool = True, log=print, progress=None, adapt_neutral: bool = False,
              crop_shifts: tuple[float, ...] | None = None, network_frames: int | None = None):
    """Bake ``video`` onto a set-up ``obj`` in the current file; returns the BakeReport.

    ``progress(done, total)`` follows the analyzed frames; ``adapt_neutral`` (with a calibration) re-estimates
    the calibration's neutral slowly from frames it calls neutral. ``crop_shifts`` (the tracker's crops) and
    ``network_frames`` (frames per network reading, ``ExpressionAnalyzer(network_every=...)``): None = as the
    preferences say (*Precise Landmarks*, *Fast Expression Network*)."""
    # the analyzer loads OpenCV, a calibration scikit-learn: when a bake runs, not at add-on load
    from ..emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from ..emotional_avatar.expression.persist import load

    classifier = load(calibration) if calibration else None
    source = open_source(str(video))
    if match_rate:
        _match_frame_rate(bpy.context.scene, getattr(source, "fps", None))
    analyzer = ExpressionAnalyzer(classifier=classifier,
                                  crop_shifts=landmark_crop_shifts() if crop_shifts is None else crop_shifts,
                                  adapt_neutral=adapt_neutral and classifier is not None,
                                  network_every=network_every() if network_frames is None else network_frames)
    report = bake_video(obj, source, analyzer, settings, frame_start, progress=progress)
    log(f"baked {report.frames} frames ({report.faces} with a face) onto '{obj.name}' at {report.fps:.0f} frames/s")
    if analyzer.adapt_neutral:
        log(f"the neutral adapted on {analyzer.adaptation.frames if analyzer.adaptation else 0} frames")
    log("stages: " + ", ".join(f"{k} {v:.2f} s" for k, v in report.stage_seconds.items()))
    log("labels: " + ", ".join(f"{k} {v}" for k, v in sorted(report.labels.items(), key=lambda kv: -kv[1])))
    return report


def save_blend(out: Path, inputs=(), what: str = "--out", backup: bool = True) -> Path | None:
    """Save the current file as a copy at ``out`` through the project's writer; returns the backup made.

    Blender writes a temp file beside ``out`` (``copy=True``: the open file keeps its own path), which
    then replaces ``out``; a previous ``out`` is kept as ``out1``, ``out2``, ... rather than Blender's one
    rotating ``.blend1``, so two runs never lose the original (``backup=False``: outputs the command
    remakes in its own folder, such as the demo's).
    """
    made = {}
    with atomic_path(out, inputs, what) as temp:
        bpy.ops.wm.save_as_mainfile(filepath=str(temp), copy=True)
        made["backup"] = keep_backup(out) if backup else None
    return made["backup"]


def apply_default_templates(head: bpy.types.Object) -> None:
    """The built-in template of each emotion (kumadori, tears, blush, eye rings) on ``head``'s skin."""
    apply_templates(head, {emotion: builtin_template(name) for emotion, name in DEFAULT_FOR_EMOTION.items()})


def run_bake(video: Path, out: Path, blend: Path | None = None, object_name: str | None = None,
             calibration: Path | None = None, settings=None, frame_start: int = 1,
             accessories: bool = True, templates: bool = True, preview: Path | None = None, log=print,
             progress=None, adapt_neutral: bool = False, crop_shifts: tuple[float, ...] | None = None,
             network_frames: int | None = None):
    """Bake ``video`` onto an avatar (from ``blend``, or the default one with its accessories and
    templates) and save ``out``; optionally render a contact sheet of baked frames to ``preview``.
    ``progress(label, done, total)``, if given, follows the analysis and the contact sheet; ``adapt_neutral``,
    ``crop_shifts`` and ``network_frames`` as ``bake_onto``. Returns the BakeReport."""
    from ..emotional_avatar.expression.persist import load      # scikit-learn: not at add-on load

    progress = progress or (lambda label, done, total: None)
    inputs = (video, blend, calibration)
    check_outputs({"--out": out, "--render-preview": preview}, inputs)   # a bad path fails before any work
    if calibration:
        load(calibration)                                   # a bad file fails before any work
    open_source(str(video)).release()                       # so does an unreadable video
    if blend is not None:
        if not Path(blend).is_file():
            raise InvalidInputError(f"no such .blend file: {blend}")
        bpy.ops.wm.open_mainfile(filepath=str(blend))
        obj = _find_avatar(object_name)
    else:
        obj = default_scene(accessories)
        if templates:
            apply_default_templates(obj)
    report = bake_onto(obj, video, calibration, settings, frame_start, match_rate=blend is None, log=log,
                       progress=lambda done, total: progress("baking", done, total), adapt_neutral=adapt_neutral,
                       crop_shifts=crop_shifts, network_frames=network_frames)
    out = Path(out).resolve()
    backup = save_blend(out, inputs)
    log(f"saved {out}" + (f" (the previous file kept as {backup.name})" if backup else ""))
    if preview is not None:
        scene = bpy.context.scene
        if scene.camera is None:
            add_camera_and_lights(scene, obj)
            configure_render(scene, "cycles", (240, 240), 8)
        render_contact_sheet(scene, obj, Path(video), report, Path(preview).resolve(),
                             progress=lambda done, total: progress("contact sheet", done, total))
        log(f"rendered {preview}")
    return report
