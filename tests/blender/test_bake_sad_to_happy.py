"""The real sad-to-happy video baked onto the default avatar with a calibration made from its own frames.

Calibration: the first half of the sad and of the happy segment (bench/labels/video_segments.csv, labelled
by eye), the calm transition frames as the neutral (the woman never shows a clear one), as in bench/videos.py.
"""

import numpy as np
import pytest
import bpy

from testdata import ROOT, shared

VIDEO = ("video", "sad_to_happy_640x360.mp4")
SAD, HAPPY, CALM = (0, 227), (248, 471), (228, 247)


@pytest.fixture(scope="module")
def baked(ext, tmp_path_factory):
    from emotional_avatar.capture import open_source
    from emotional_avatar.expression.calibration import UserClassifier
    from emotional_avatar.expression.features import features, make_neutral
    from emotional_avatar.expression.persist import save
    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar_extension.operators.jobs import run_bake

    tracker, marks = FaceTracker(), []
    source = open_source(str(shared(*VIDEO)))
    while (frame := source.read()) is not None:
        marks.append(tracker.update(frame.rgb).landmarks)
    source.release()
    neutral = make_neutral(np.array(marks[CALM[0]:CALM[1] + 1]))
    train = list(range(SAD[0], (SAD[0] + SAD[1]) // 2)) + list(range(HAPPY[0], (HAPPY[0] + HAPPY[1]) // 2))
    X = np.array([features(marks[i], neutral)[0] for i in train])
    y = np.array(["sad" if i <= SAD[1] else "happy" for i in train])
    folder = tmp_path_factory.mktemp("bake")
    save(UserClassifier(neutral, X, y), folder / "her.json")
    out = folder / "baked.blend"
    report = run_bake(shared(*VIDEO), out, calibration=folder / "her.json", templates=False, log=lambda *_: None)
    return report, out


def test_sad_dominates_the_first_part_and_happy_the_last(baked):
    report, _ = baked
    sad, happy = report.channel("EA sad"), report.channel("EA happy")
    test_sad = slice((SAD[0] + SAD[1]) // 2, SAD[1] + 1)          # the halves not used for calibration
    test_happy = slice((HAPPY[0] + HAPPY[1]) // 2, HAPPY[1] + 1)
    print(f"held-out sad part: sad {sad[test_sad].mean():.2f} happy {happy[test_sad].mean():.2f}; "
          f"happy part: sad {sad[test_happy].mean():.2f} happy {happy[test_happy].mean():.2f}")
    assert sad[:SAD[1] + 1].mean() > 2 * happy[:SAD[1] + 1].mean()
    assert sad[test_sad].mean() > happy[test_sad].mean()
    assert happy[HAPPY[0]:].mean() > 4 * sad[HAPPY[0]:].mean()
    assert (happy[test_happy] > sad[test_happy]).mean() > 0.9


def test_accessories_stay_on_the_skin_in_every_frame(baked):
    from emotional_avatar.accessories import Surface
    from emotional_avatar.accessories.evaluation import clearance_change
    from emotional_avatar_extension.operators.adapters.accessory_binding import accessories_of, follower_for
    from emotional_avatar_extension.operators.adapters.meshes import polymesh_from_mesh

    _, path = baked
    bpy.ops.wm.open_mainfile(filepath=str(path))
    head = bpy.data.objects["Avatar Head"]
    tris = polymesh_from_mesh(head.data).triangulate()[0]

    def evaluated(obj):
        mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        co = np.empty(len(mesh.vertices) * 3)
        mesh.vertices.foreach_get("co", co)
        return co.reshape(-1, 3)

    scene = bpy.context.scene
    rest_face = polymesh_from_mesh(head.data).vertices
    rest_surface = Surface(rest_face, tris)
    worst = {}
    for accessory in accessories_of(head):
        if getattr(follower_for(accessory), "motion", "deform") == "rigid":
            continue                        # the teeth and tongue keep their shape on the jaw (test_teeth.py)
        rest = polymesh_from_mesh(accessory.data).vertices
        contact = follower_for(accessory).binding.accessory_vertices      # the LD points, on the skin
        for frame in range(scene.frame_start, scene.frame_end + 1, 3):       # every 3rd of 472 frames
            scene.frame_set(frame)
            moved, face = evaluated(accessory), Surface(evaluated(head), tris)
            for part, index, near in (("contact layer", contact, 1.0), ("all within 5 mm", slice(None), 0.05)):
                change = clearance_change(rest_surface, rest[index], face, moved[index], near=near)
                for k in ("gap", "penetration"):
                    key = (accessory.name, part, k)
                    worst[key] = max(worst.get(key, 0.0), change[k])
    for (name, part, k), value in sorted(worst.items()):
        print(f"{name}, {part}: worst {k} {value:.4f} dm")
    contact = [v for (name, part, k), v in worst.items() if part == "contact layer"]
    assert max(contact) < 0.005                                        # the binding holds: < 0.5 mm
    # the rest of the accessory follows through its own smooth basis, not glued: beard hair-card roots within
    # 5 mm of the skin drift off it by up to 0.047 dm at a full smile and 0.084 dm with the mouth also
    # open by 0.2 (measured on the default avatar; which roots fall inside 5 mm moves with the beard's fit)
    assert max(worst.values()) < 0.1                                   # nothing near the skin moves 1 cm off it


def test_the_blend_reopens_with_the_animation(baked):
    from bpy_extras import anim_utils

    report, path = baked
    bpy.ops.wm.open_mainfile(filepath=str(path))
    keys = bpy.data.objects["Avatar Head"].data.shape_keys
    anim = keys.animation_data
    fcurves = (anim.action.fcurves if bpy.app.version < (5, 0, 0)
               else anim_utils.action_get_channelbag_for_slot(anim.action, anim.action_slot).fcurves)
    happy = fcurves.find('key_blocks["EA happy"].value')
    assert len(happy.keyframe_points) == report.frames == 472
    baked_values = np.array([k.co[1] for k in happy.keyframe_points])
    assert np.allclose(baked_values, report.channel("EA happy"), atol=1e-6)
    assert bpy.context.scene.render.fps == 24 and bpy.context.scene.render.fps_base == pytest.approx(1.001)
