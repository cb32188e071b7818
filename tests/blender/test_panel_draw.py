"""Every sidebar panel's draw() in every state, with a recording stand-in layout that checks names."""

import json

import bpy
import pytest

from panelkit import draw


@pytest.fixture
def panels(ext):
    return ext.panels.classes


def _draw_all(panels):
    return {cls.__name__: draw(cls) for cls in panels}


def test_every_panel_draws_without_an_avatar(ext, empty_scene, panels):
    out = _draw_all(panels)
    assert len(out) == 7
    main = out["VIEW3D_PT_emotional_avatar"]
    assert main.operators() == ["avatar.add_default_avatar"] and "No avatar selected" in main.labels()
    assert "Select the avatar" in out["VIEW3D_PT_emotional_avatar_accessories"].labels()
    assert "Select the avatar" in out["VIEW3D_PT_emotional_avatar_templates"].labels()
    assert "avatar.live" in out["VIEW3D_PT_emotional_avatar_live"].operators()
    assert "Uncalibrated" in out["VIEW3D_PT_emotional_avatar_calibration"].labels()
    assert "Choose the video to bake" in out["VIEW3D_PT_emotional_avatar_bake"].labels()


def test_panels_follow_the_avatar_from_plain_mesh_to_set_up(ext, empty_scene, panels):
    bpy.ops.mesh.primitive_cube_add()
    main = draw(bpy.types.VIEW3D_PT_emotional_avatar)
    assert "Cube: not an avatar yet" in main.labels() and "avatar.setup_avatar" in main.operators()
    bpy.ops.avatar.add_default_avatar()
    main = draw(bpy.types.VIEW3D_PT_emotional_avatar)
    assert "52 face units" in main.labels() and "Not set up" in main.labels()
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.add_default_accessories(beard=True, moustache=True) == {'FINISHED'}
    bpy.context.view_layer.objects.active = bpy.data.objects["Avatar Head Beard"]   # an accessory active
    out = _draw_all(panels)
    assert "100 handles" in out["VIEW3D_PT_emotional_avatar"].labels()
    listed = out["VIEW3D_PT_emotional_avatar_accessories"].labels()
    assert all(f"Avatar Head {n}" in listed for n in ("Beard", "Moustache", "Topknot"))
    assert {"avatar.show_handle_markers", "avatar.resnap_handles"} <= set(out["VIEW3D_PT_emotional_avatar"].operators())
    templates = out["VIEW3D_PT_emotional_avatar_templates"]
    assert templates.operators() == ["avatar.apply_templates"] and "No templates in the skin" in templates.labels()


@pytest.mark.parametrize("kind,path", [('CAMERA', ""), ('VIDEO', ""), ('VIDEO', "//clip.mp4")])
@pytest.mark.parametrize("preview", [True, False])
def test_source_panel_in_each_source_state(ext, empty_scene, kind, path, preview):
    settings = bpy.context.scene.emotional_avatar
    settings.source_kind, settings.video_path, settings.show_preview = kind, path, preview
    layout = draw(bpy.types.VIEW3D_PT_emotional_avatar_source)
    props = [v for k, v in layout.calls if k == "prop"]
    assert ("camera_index" in props) == (kind == 'CAMERA') and ("video_path" in props) == (kind == 'VIDEO')
    assert ("Choose a video file" in layout.labels()) == (kind == 'VIDEO' and not path)
    assert ("EA Camera Preview" in layout.labels()) == preview


def test_live_panel_while_running_shows_stop_fps_and_bars(ext, empty_scene, panels):
    settings = bpy.context.scene.emotional_avatar
    settings.live_running, settings.live_fps, settings.live_latency_ms = True, 29.6, 18.2
    settings.live_label, settings.live_probabilities = "happy", (0.1, 0.8, 0.0, 0.05, 0.05)
    settings.live_message = "starting the camera..."
    layout = draw(bpy.types.VIEW3D_PT_emotional_avatar_live)
    assert layout.operators() == ["avatar.live_stop", "avatar.live_view", "avatar.live_view"]
    assert "30 fps" in layout.labels() and "18 ms latency" in layout.labels() and "Expression: happy" in layout.labels()
    assert [v for k, v in layout.calls if k == "prop"].count("live_probabilities") == 5
    assert "Viewport redraw" not in layout.labels()              # not measured yet
    _draw_all(panels)


@pytest.mark.parametrize("redraw_ms, slow", [(12.0, False), (650.0, True)])
def test_live_panel_says_when_the_viewport_is_too_slow(ext, empty_scene, redraw_ms, slow):
    settings = bpy.context.scene.emotional_avatar
    settings.live_running, settings.live_redraw_ms = True, redraw_ms
    labels = draw(bpy.types.VIEW3D_PT_emotional_avatar_live).labels()
    assert f"Viewport redraw {redraw_ms:.0f} ms" in labels
    assert ("slow here" in labels) == slow and ("Hide the 3D view for more frames" in labels) == slow


@pytest.mark.parametrize("stage", ["starting", "countdown", "recording", "training"])
def test_calibration_panel_while_recording(ext, empty_scene, stage):
    settings = bpy.context.scene.emotional_avatar
    settings.calibration_running, settings.calibration_stage = True, stage
    settings.calibration_prompt = "" if stage == "starting" else "Make a happy face"
    settings.calibration_countdown_left, settings.calibration_recorded = 2.4, 12
    layout = draw(bpy.types.VIEW3D_PT_emotional_avatar_calibration)
    assert layout.operators() == ["avatar.calibrate_stop"]
    expected = {"starting": "Starting the camera", "countdown": "Recording in 2 s",
                "recording": "Recorded 12 / 30 frames", "training": "Training"}[stage]
    assert expected in layout.labels()


def test_calibration_panel_shows_accuracy_confusion_and_warnings(ext, empty_scene, panels):
    settings = bpy.context.scene.emotional_avatar
    settings.calibration_path = "//me.json"
    report = {"classes": ["neutral", "happy", "sad"], "accuracy": 0.83,
              "recall": {"neutral": 0.95, "happy": 1.0, "sad": 0.55},
              "confusion": [[19, 0, 1], [0, 20, 0], [9, 0, 11]],
              "warnings": ["'sad' is recognised in only 55% of its frames (< 90%); record it again, more distinctly"]}
    settings.calibration_report = json.dumps(report)
    layout = draw(bpy.types.VIEW3D_PT_emotional_avatar_calibration)
    labels = layout.labels()
    assert "Balanced accuracy 83% on held-out folds" in labels and "sad 55%" in labels and "| 9 |" in labels
    assert "record it again" in labels and "avatar.calibrate" in layout.operators()
    # a class below 0.6 recall and two classes that look alike are drawn in red
    report.update({"balanced_accuracy": 0.78, "across": "takes", "weak": ["sad"], "alike": [["neutral", "sad"]],
                   "warnings": report["warnings"] + ["'neutral' and 'sad' look alike"]})
    settings.calibration_report = json.dumps(report)
    layout = draw(bpy.types.VIEW3D_PT_emotional_avatar_calibration)
    assert "Balanced accuracy 78% on held-out takes" in layout.labels()
    red = layout.red_labels()
    assert "sad 55%" in red and "look alike" in red and "record it again" in red and "happy 100%" not in red
    settings.calibration_report = json.dumps({"error": "the source ended before the calibration was complete"})
    assert "source ended" in draw(bpy.types.VIEW3D_PT_emotional_avatar_calibration).labels()
    settings.calibration_report = "not json"
    draw(bpy.types.VIEW3D_PT_emotional_avatar_calibration)
    _draw_all(panels)


def test_bake_panel_passes_the_scene_settings_to_the_operator(ext, empty_scene):
    settings = bpy.context.scene.emotional_avatar
    settings.video_path, settings.calibration_path, settings.bake_frame_start = "//a.mp4", "//me.json", 10
    settings.gain = 1.5
    layout = RecordingLayoutProbe.draw()
    assert layout.values["filepath"] == "//a.mp4" and layout.values["frame_start"] == 10
    assert layout.values["gain"] == pytest.approx(1.5) and layout.values["calibration"] == "//me.json"


class RecordingLayoutProbe:
    @staticmethod
    def draw():
        import panelkit

        made = []
        original = panelkit.RecordingLayout.operator

        def operator(self, idname, **kw):
            props = original(self, idname, **kw)
            made.append(props)
            return props
        panelkit.RecordingLayout.operator = operator
        try:
            panelkit.draw(bpy.types.VIEW3D_PT_emotional_avatar_bake)
        finally:
            panelkit.RecordingLayout.operator = original
        return made[0]


def test_recording_layout_catches_a_wrong_property_name(ext, empty_scene):
    import panelkit

    with pytest.raises(AssertionError):
        panelkit.RecordingLayout().prop(bpy.context.scene.emotional_avatar, "no_such_setting")
    with pytest.raises(AssertionError):
        panelkit.RecordingLayout().operator("avatar.no_such_operator")
