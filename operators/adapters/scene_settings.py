"""The scene's settings (and the preferences) read into the core's inputs: the drive settings, the capture
source, the expression analyzer. The one place that lists the drive settings the user sets."""

from __future__ import annotations

import bpy

from ...emotional_avatar.animation.driver import DriveSettings
from ...emotional_avatar.capture import open_source
from ...emotional_avatar.capture.camera import CameraSource
from ...emotional_avatar.errors import InvalidInputError
from ...emotional_avatar.landmarks.smoothing import OneEuroFilter
from ...emotional_avatar.live.paced import PacedSource
from ... import properties        # read when called: the preferences may change (and tests replace them)

#: the DriveSettings fields shown to the user: the scene's settings, the Bake operator and the Bake panel
#: carry properties of these names
DRIVE_FIELDS = ("gain", "mirror_mix", "smoothing", "head_rotation", "blink", "gaze")


def drive_values(source, **overrides) -> dict:
    """``DRIVE_FIELDS`` read from ``source`` (any object with properties of those names), ``overrides`` on top."""
    return {**{name: getattr(source, name) for name in DRIVE_FIELDS}, **overrides}


def drive_settings(source, **overrides) -> DriveSettings:
    """The DriveSettings that ``source``'s properties say (see ``drive_values``)."""
    return DriveSettings(**drive_values(source, **overrides))


def copy_drive_fields(source, target) -> None:
    """Every drive setting of ``source`` onto ``target`` (the scene's settings onto the Bake operator)."""
    for name, value in drive_values(source).items():
        setattr(target, name, value)


def effective_smoothing(settings) -> float:
    """The scene's smoothing, or the preferences' default when the scene never set it."""
    prefs = properties.preferences()
    if prefs is not None and not settings.is_property_set("smoothing"):
        return prefs.default_smoothing
    return settings.smoothing


def live_drive_values(settings) -> dict:
    """The drive settings live mode uses: the scene's, its smoothing as ``effective_smoothing`` says."""
    return drive_values(settings, smoothing=effective_smoothing(settings))


def live_drive_settings(settings) -> DriveSettings:
    """The DriveSettings live mode starts with (see ``live_drive_values``)."""
    return DriveSettings(**live_drive_values(settings))


def source_factory(settings, paced: bool = True):
    """A callable opening the scene's capture source (called on a worker thread)."""
    prefs = properties.preferences()
    backend = prefs.camera_backend if prefs is not None else None
    if settings.source_kind == 'CAMERA':
        index = settings.camera_index

        def make():
            return CameraSource(index, backend=backend)
        return make
    path = bpy.path.abspath(settings.video_path)
    if not settings.video_path:
        raise InvalidInputError("choose a video file (or switch the source to Webcam)")
    loop = settings.loop_video

    def make_video():
        if paced:
            return PacedSource(path, loop=loop)
        return open_source(path)
    return make_video


def adapts_neutral(settings) -> bool:
    """Whether live mode adapts the neutral: "Adapt Neutral" on and a calibration (it adapts the calibration's
    neutral; the person-independent network has none to adapt)."""
    return bool(settings.adapt_neutral and settings.calibration_path)


def analyzer_factory(settings):
    """A callable building the ExpressionAnalyzer (loads the calibration and the models; worker thread)."""
    path = bpy.path.abspath(settings.calibration_path) if settings.calibration_path else ""
    use_filter = settings.landmark_filter
    adapt = adapts_neutral(settings)
    crop_shifts = properties.landmark_crop_shifts()          # read here: bpy only on the main thread
    every = properties.network_every()

    def make():
        # the analyzer loads OpenCV and a calibration scikit-learn: on the worker, never at add-on load
        from ...emotional_avatar.expression.analyzer import ExpressionAnalyzer
        from ...emotional_avatar.expression.persist import load

        classifier = load(path) if path else None
        return ExpressionAnalyzer(classifier=classifier, smoothing=OneEuroFilter() if use_filter else None,
                                  crop_shifts=crop_shifts, adapt_neutral=adapt, network_every=every)
    return make
