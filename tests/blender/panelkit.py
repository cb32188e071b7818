"""Test helpers for the sidebar: a recording stand-in layout, stand-in events, a set-up default avatar."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import bpy


class OperatorProps:
    """What ``layout.operator`` returns: assignments must name real properties of the operator."""

    def __init__(self, idname):
        category, name = idname.split(".")
        try:
            self.__dict__["_rna"] = getattr(getattr(bpy.ops, category), name).get_rna_type()
        except KeyError:
            raise AssertionError(f"no operator {idname}") from None
        self.__dict__["values"] = {}

    def __setattr__(self, name, value):
        assert name in self._rna.properties, f"operator {self._rna.identifier} has no property {name!r}"
        self.values[name] = value


class RecordingLayout:
    """Stands in for ``UILayout``; every call is recorded in ``calls`` (shared with sub-layouts).

    ``prop`` checks that the property exists on its data, ``operator`` that the operator is registered,
    so a typo in a panel fails the test instead of passing silently. Labels drawn in a layout with
    ``alert = True`` (Blender draws them red) are also recorded as "alert".
    """

    alert = False

    def __init__(self, calls=None):
        self.calls = [] if calls is None else calls

    def _child(self, kind):
        self.calls.append((kind, None))
        return RecordingLayout(self.calls)

    def row(self, **kw):
        return self._child("row")

    def column(self, **kw):
        return self._child("column")

    def box(self, **kw):
        return self._child("box")

    def split(self, **kw):
        return self._child("split")

    def separator(self, **kw):
        self.calls.append(("separator", None))

    def label(self, text="", **kw):
        self.calls.append(("label", text))
        if self.alert:
            self.calls.append(("alert", text))

    def progress(self, text="", factor=0.0, **kw):
        assert "progress" in bpy.types.UILayout.bl_rna.functions, "UILayout.progress needs Blender 4.0+"
        assert 0.0 <= factor <= 1.0
        self.calls.append(("progress", text))

    def prop(self, data, name, **kw):
        assert name in data.bl_rna.properties, f"{data} has no property {name!r}"
        index = kw.get("index", -1)
        if index >= 0:
            assert index < data.bl_rna.properties[name].array_length
        self.calls.append(("prop", name))

    def operator(self, idname, **kw):
        props = OperatorProps(idname)        # raises AssertionError for an unknown operator
        self.calls.append(("operator", idname))
        return props

    def labels(self) -> str:
        return " | ".join(text for kind, text in self.calls if kind == "label")

    def red_labels(self) -> str:
        """The labels drawn in red (an ``alert`` layout)."""
        return " | ".join(text for kind, text in self.calls if kind == "alert")

    def operators(self) -> list[str]:
        return [v for kind, v in self.calls if kind == "operator"]


def draw(panel_cls, context=None) -> RecordingLayout:
    layout = RecordingLayout()
    panel_cls.draw(SimpleNamespace(layout=layout), context or bpy.context)
    return layout


TIMER = SimpleNamespace(type='TIMER', value='NOTHING')
ESC = SimpleNamespace(type='ESC', value='PRESS')


def drive_modal(operator, until, timeout=30.0, step=1.0 / 60.0):
    """Call ``operator.modal`` with timer events every ``step`` s until ``until()`` or a non-running result."""
    end = time.monotonic() + timeout
    result = {'PASS_THROUGH'}
    while time.monotonic() < end and result == {'PASS_THROUGH'} and not until():
        result = operator.modal(bpy.context, TIMER)
        time.sleep(step)
    return result


def our_threads() -> list[str]:
    return [t.name for t in threading.enumerate() if t.name.startswith("emotional-avatar")]


def make_avatar(accessories: bool = False):
    """The default avatar, set up (and with all four generated accessories, beard and moustache included):
    the active object."""
    assert bpy.ops.avatar.add_default_avatar('EXEC_DEFAULT') == {'FINISHED'}
    assert bpy.ops.avatar.setup_avatar('EXEC_DEFAULT') == {'FINISHED'}
    if accessories:
        assert bpy.ops.avatar.add_default_accessories('EXEC_DEFAULT', beard=True, moustache=True) == {'FINISHED'}
        head = bpy.data.objects["Avatar Head"]
        for obj in bpy.context.selected_objects:
            obj.select_set(False)
        head.select_set(True)
        bpy.context.view_layer.objects.active = head
    return bpy.context.active_object


def run_panel_calibration(video: str, classes=(True, True, False, False, False), frames: int = 4,
                          countdown: float = 0.3, **settings):
    """Start a calibration as the panel's button does, on a shared video, wait for it and return the wizard.

    ``settings``: more scene settings to set first (e.g. ``calibration_network=True``).
    """
    from emotional_avatar_extension.operators import calibrate
    from testdata import shared

    scene = bpy.context.scene.emotional_avatar
    scene.source_kind = 'VIDEO'
    scene.video_path = str(shared("video", video))
    # 0.3 s of countdown (in video time) before each: the smile video's neutral from frame 9, its smile
    # from frame ~22; with none, both would be recorded from its first, neutral frames
    scene.calibration_frames, scene.calibration_countdown, scene.calibration_classes = frames, countdown, classes
    scene.calibration_takes = 1            # the sample videos show each expression in one stretch
    for name, value in settings.items():
        setattr(scene, name, value)
    run = calibrate.start_calibration(bpy.context)
    try:
        run.wizard._thread.join(90)
    finally:
        calibrate.stop_calibration()
    assert run.wizard.status.stage == "done", run.wizard.status.message
    return run.wizard
