"""Settings the user edits (Scene PropertyGroup) and the extension's preferences; status the panels show.

Live and calibration status fields are written by the running operators each tick and only read by
the panels. Everything is attached in ``register()`` and removed in ``unregister()``.
"""

import os

import bpy
from bpy.props import (BoolProperty, BoolVectorProperty, EnumProperty, FloatProperty, FloatVectorProperty, IntProperty,
                       PointerProperty, StringProperty)

from .emotional_avatar.assets.paths import MODEL_FILES, data_dir
from .emotional_avatar.landmarks.tracker import CROP_SHIFTS

# "//" paths (relative to the .blend) need this option from Blender 4.5 on; older versions take them as they are
RELATIVE = {'PATH_SUPPORTS_BLEND_RELATIVE'} if bpy.app.version >= (4, 5, 0) else set()

CLASS_NAMES = ("neutral", "happy", "angry", "surprised", "sad")     # == emotional_avatar.expression.CLASSES

BACKENDS = (('AUTO', "Automatic", "The platform's native API first (V4L2, AVFoundation, MSMF then DirectShow)"),
            ('CAP_V4L2', "V4L2", "Linux"), ('CAP_AVFOUNDATION', "AVFoundation", "macOS"),
            ('CAP_MSMF', "Media Foundation", "Windows"), ('CAP_DSHOW', "DirectShow", "Windows, older cameras"),
            ('CAP_ANY', "OpenCV's Choice", "Let OpenCV pick"))


def landmark_crop_shifts(context=None) -> tuple[float, ...]:
    """The tracker's crops from the preferences: two (the default) or one ("Precise Landmarks" off)."""
    prefs = preferences(context)
    return CROP_SHIFTS if prefs is None or prefs.precise_landmarks else (0.0,)


#: "Fast Expression Network" on: the network reads one tracked frame in this many (``ExpressionAnalyzer``)
FAST_NETWORK_EVERY = 2


def network_every(context=None) -> int:
    """Frames per expression-network reading from the preferences: 1 (the default) or FAST_NETWORK_EVERY."""
    prefs = preferences(context)
    return FAST_NETWORK_EVERY if prefs is not None and prefs.fast_network else 1


def preferences(context=None):
    """The extension's AddonPreferences, or None when it is not registered as an add-on (tests, CLI)."""
    context = context or bpy.context
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon is not None else None


def model_status() -> list[tuple[str, bool, str]]:
    """(file name, present, folder) for every landmark model file."""
    folder = data_dir() / "models"
    return [(name, (folder / name).is_file(), str(folder)) for name in MODEL_FILES.values()]


def _apply_model_dir(self, context):
    if self.model_dir:
        os.environ["EMOTIONAL_AVATAR_DATA"] = bpy.path.abspath(self.model_dir)


class AvatarPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    model_dir: StringProperty(name="Model Files", subtype='DIR_PATH', update=_apply_model_dir,
                              description="Folder with models/ and avatar/ (empty: the files inside the extension)")
    camera_backend: EnumProperty(name="Camera Backend", items=BACKENDS, default='AUTO',
                                 description="OpenCV capture API used to open webcams")
    default_smoothing: FloatProperty(name="Default Smoothing", default=0.5, min=0.0, max=0.99,
                                     description="Smoothing given to new scenes' live mode")
    precise_landmarks: BoolProperty(name="Precise Landmarks", default=True,
                                    description="Track every frame on two face crops and average them: steadier "
                                                "points and better recognition for ~3 ms more a frame. A "
                                                "calibration keeps the setting it was recorded with")
    fast_network: BoolProperty(name="Fast Expression Network", default=False,
                               description="Live mode and bake run the expression network on every other frame "
                                           "and reuse its reading between: ~2 ms a frame less on one core; with "
                                           "Precise Landmarks off, over 100 frames/s (photos always read it)")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "model_dir")
        for name, ok, where in model_status():
            layout.label(text=f"{name}: {'found' if ok else 'missing'} ({where})", icon='CHECKMARK' if ok else 'ERROR')
        layout.prop(self, "camera_backend")
        layout.prop(self, "default_smoothing")
        layout.prop(self, "precise_landmarks")
        layout.prop(self, "fast_network")



class SceneSettings(bpy.types.PropertyGroup):
    # capture source
    source_kind: EnumProperty(name="Source", items=(('CAMERA', "Webcam", "A webcam by index"),
                                                    ('VIDEO', "Video File", "A video played in real time")))
    camera_index: IntProperty(name="Camera", default=0, min=0, max=16)
    video_path: StringProperty(name="Video", subtype='FILE_PATH', options=RELATIVE)
    loop_video: BoolProperty(name="Loop", default=True, description="Restart the video at its end (live mode)")
    # live controls (read by the running session every tick)
    gain: FloatProperty(name="Gain", default=1.0, min=0.0, max=3.0, description="Emotion intensity")
    mirror_mix: FloatProperty(name="Mirror Mix", default=0.0, min=0.0, max=1.0, subtype='FACTOR',
                              description="0: emphasised expressions, 1: mirror the user's own motion")
    smoothing: FloatProperty(name="Smoothing", default=0.5, min=0.0, max=0.99, subtype='FACTOR')
    landmark_filter: BoolProperty(name="Landmark Filter", default=True,
                                  description="One Euro filter on the landmarks (less jitter, a little lag)")
    head_rotation: BoolProperty(name="Head Rotation", default=True)
    blink: BoolProperty(name="Blink", default=True,
                        description="The avatar's eyelids follow yours: it blinks and squints when you do")
    gaze: BoolProperty(name="Gaze", default=True,
                       description="The avatar's eyes turn where yours look (relative to your neutral, when you "
                                   "look at the screen)")
    adapt_neutral: BoolProperty(
        name="Adapt Neutral", default=False,
        description="For a calibration made in another session or light: live mode and bake re-estimate your "
                    "neutral face slowly from the frames the calibration calls neutral, within a small bound, "
                    "so a relaxed face is not read as sad or angry. Needs a calibration (ignored without one); "
                    "set before Start Live")
    show_preview: BoolProperty(name="Camera Preview", default=True,
                               description="Update the 'EA Camera Preview' image (5 per second)")
    # live status (written by the live operator)
    live_running: BoolProperty(name="Live", default=False)
    live_fps: FloatProperty(name="FPS", default=0.0)
    live_latency_ms: FloatProperty(name="Latency", default=0.0)
    live_redraw_ms: FloatProperty(name="Viewport Redraw", default=0.0,
                                  description="Median time the 3D view takes to draw while live mode runs")
    live_label: StringProperty(name="Expression", default="")
    live_probabilities: FloatVectorProperty(name="Probabilities", size=5, min=0.0, max=1.0)
    live_message: StringProperty(name="Message", default="")
    live_neutral_adapted: IntProperty(name="Neutral Adapted", default=-1,
                                      description="Frames that have adapted the neutral so far (-1: not adapting)")
    # calibration
    calibration_path: StringProperty(name="Calibration", subtype='FILE_PATH', options=RELATIVE,
                                     description="Per-user calibration JSON used by live mode and bake")
    calibration_frames: IntProperty(name="Frames per Expression", default=30, min=3, max=600)
    calibration_takes: IntProperty(
        name="Takes per Expression", default=2, min=1, max=5,
        description="Record every expression in this many short takes, in rounds; the report is then a test on "
                    "takes it was not trained on (1 take: validated on parts of one take, optimistic)")
    calibration_countdown: FloatProperty(name="Countdown", default=3.0, min=0.0, max=10.0, unit='TIME_ABSOLUTE')
    calibration_classes: BoolVectorProperty(name="Expressions", size=5, default=(True,) * 5)
    calibration_network: BoolProperty(
        name="With the Expression Network", default=True,
        description="Also train on the expression network's output: a calibration of a few short takes then "
                    "still knows a laugh bigger than the smile it recorded (off: the geometry alone, ~4 ms a "
                    "frame faster in live mode and bake, but it misreads expressions stronger than its takes)")
    calibration_running: BoolProperty(default=False)
    calibration_stage: StringProperty(default="")
    calibration_prompt: StringProperty(default="")
    calibration_countdown_left: FloatProperty(default=0.0)
    calibration_recorded: IntProperty(default=0)
    calibration_accuracy: FloatProperty(default=-1.0)
    calibration_report: StringProperty(default="", description="Last report as JSON: classes, confusion, warnings")
    # bake
    bake_frame_start: IntProperty(name="Start Frame", default=1)
    bake_progress: FloatProperty(default=0.0, subtype='FACTOR', min=0.0, max=1.0)
    # bake status (written by the modal bake)
    bake_running: BoolProperty(default=False)
    bake_frames_done: IntProperty(default=0)
    bake_frames_total: IntProperty(default=0)
    bake_message: StringProperty(default="", description="The last bake's outcome, or what a running one does")


classes = (AvatarPreferences, SceneSettings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.emotional_avatar = PointerProperty(type=SceneSettings)
    prefs = preferences()
    if prefs is not None and prefs.model_dir:
        _apply_model_dir(prefs, bpy.context)


def unregister():
    del bpy.types.Scene.emotional_avatar
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
