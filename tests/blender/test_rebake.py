"""A bake owns its channels: baking again replaces everything the first bake keyed, mirror keys included."""

import bpy
import pytest

from emotional_avatar.animation.driver import DriveSettings
from testdata import shared

CLIP = ("video", "smile_neutral_640x360.mp4")


def _bake(head, settings, scene=None):
    from emotional_avatar.capture import open_source
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar.animation.bake import analyze_for_bake
    from emotional_avatar_extension.operators.adapters.bake_writer import write_bake
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar

    avatar = LiveAvatar(head, settings)
    report = analyze_for_bake(avatar.driver, open_source(str(shared(*CLIP))), ExpressionAnalyzer())
    return write_bake(head, avatar, report, 1, scene)


def _paths(id_data):
    from emotional_avatar_extension.operators.adapters.keyframes import fcurves_of

    return {(f.data_path, f.array_index) for f in fcurves_of(id_data)}


@pytest.fixture
def set_up(ext, empty_scene):
    assert bpy.ops.avatar.add_default_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    assert bpy.ops.avatar.add_default_accessories(moustache=True, topknot=False, eyebrows=False) == {'FINISHED'}
    return bpy.data.objects["Avatar Head"]


def test_rebaking_clears_the_first_bakes_mirror_keys_and_head_keys(set_up):
    from emotional_avatar_extension.operators.adapters.head_turn import control_of

    head = set_up
    moustache = next(o for o in head.children if "Moustache" in o.name)
    _bake(head, DriveSettings(mirror_mix=0.6))
    mirrors = [k.name for k in head.data.shape_keys.key_blocks if k.name.startswith("EA mirror ")]
    assert mirrors and all(moustache.data.shape_keys.key_blocks.get(n) for n in mirrors)
    control = control_of(head)
    assert ("rotation_quaternion", 0) in _paths(control) and not _paths(head)      # the neck-bending turn

    _bake(head, DriveSettings(mirror_mix=0.0, head_rotation=False))
    for target in (head, moustache):
        names = [k.name for k in target.data.shape_keys.key_blocks]
        assert not any(n.startswith("EA mirror ") for n in names), names
        assert not any("EA mirror" in path for path, _ in _paths(target.data.shape_keys))
    assert not {p for p, _ in _paths(head) | _paths(control)} & {"location", "rotation_quaternion"}   # turn gone
    assert ('key_blocks["EA happy"].value', 0) in _paths(head.data.shape_keys)


def test_a_users_own_keys_survive_a_rebake(set_up):
    """Only set-up's reserved "EA " channels are the bake's: a user's own animation stays."""
    head = set_up
    keys = head.data.shape_keys
    keys.key_blocks["jawOpen"].value = 0.3
    keys.key_blocks["jawOpen"].keyframe_insert("value", frame=5)
    _bake(head, DriveSettings(mirror_mix=0.5))
    _bake(head, DriveSettings(mirror_mix=0.5))
    assert ('key_blocks["jawOpen"].value', 0) in _paths(keys)


def test_the_bake_uses_the_scene_it_started_in(set_up):
    """The user may switch scenes during a modal bake: the keys still go to the scene the bake started in."""
    head = set_up
    start = bpy.context.scene
    start.render.fps, start.render.fps_base = 24, 1.0
    other = bpy.data.scenes.new("Other")
    other.render.fps, other.frame_end = 60, 250
    with bpy.context.temp_override(scene=other):
        assert bpy.context.scene == other
        report = _bake(head, DriveSettings(), scene=start)
    assert start.frame_end == int(-(-(1 + report.times[-1] * 24) // 1))       # ceil, at the start scene's rate
    assert other.frame_end == 250


def test_rebaking_an_avatar_baked_before_the_head_turn_control_clears_the_objects_turn(set_up):
    """A face baked as an object (before set-up made the control) and set up again: the new bake owns both."""
    from emotional_avatar_extension.operators.adapters.head_turn import MODIFIER, control_of

    head = set_up
    control = control_of(head)
    bpy.data.objects.remove(control)                               # the older set-up had no control
    for obj in [head, *head.children]:
        if obj.modifiers.get(MODIFIER):                            # (the moustache came after set-up: none)
            obj.modifiers.remove(obj.modifiers[MODIFIER])
    _bake(head, DriveSettings())
    assert ("rotation_quaternion", 0) in _paths(head)              # turned as an object, as before
    bpy.context.view_layer.objects.active = head
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    _bake(head, DriveSettings())
    assert not {p for p, _ in _paths(head)} & {"location", "rotation_quaternion"}
    assert ("rotation_quaternion", 0) in _paths(control_of(head))
