"""The default avatar's teeth, gums and tongue: bound like accessories, inside the mouth at every key, seen when
the mouth opens.

The set-up default avatar (``jobs.default_scene``) is posed the way live mode poses it (``LiveAvatar.apply``
for the "EA ..." keys; the ARKit keys' values written on the face and on each part's key of that name, as
``LiveAccessory`` writes a frame's values) and read back evaluated, with its shape keys and hooks.
"""

import numpy as np
import pytest
import bpy

from emotional_avatar.animation.driver import DriveFrame
from emotional_avatar.avatar.mouth import first_surface_inside_mouth, lip_polygons, opening_rim
from meshdata import evaluated_vertices

EA_KEYS = ("EA happy", "EA angry", "EA surprised", "EA sad", "EA detail mouth open", "EA detail brow narrow")
ARKIT_KEYS = (("jawOpen",), ("mouthSmileLeft",), ("mouthSmileRight",), ("mouthSmileLeft", "mouthSmileRight"))
PARTS = ("Upper Teeth", "Lower Teeth", "Tongue")


@pytest.fixture(scope="module")
def scene_file(ext, tmp_path_factory):
    """The set-up default avatar with its default accessories, saved once."""
    from emotional_avatar_extension.operators.jobs import default_scene

    default_scene()
    path = str(tmp_path_factory.mktemp("teeth") / "teeth.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    return path


@pytest.fixture
def head(scene_file):
    bpy.ops.wm.open_mainfile(filepath=scene_file)
    return bpy.data.objects["Avatar Head"]


def _parts(head):
    return {name: bpy.data.objects[f"{head.name} {name}"] for name in PARTS}



def _triangles(obj) -> np.ndarray:
    from emotional_avatar_extension.operators.adapters.meshes import polymesh_from_mesh

    return polymesh_from_mesh(obj.data).triangulate()[0]


def _pose(head, live, names):
    """Every key at 0, then ``names`` at 1: "EA" keys through live mode's step, ARKit keys on every mesh."""
    values = {name: 0.0 for name in live.keys}
    values.update({name: 1.0 for name in names if name.startswith("EA ")})
    live.apply(DriveFrame(values, None, None, "neutral", True))
    for obj in (head, *head.children):
        keys = obj.data.shape_keys.key_blocks if obj.type == 'MESH' and obj.data.shape_keys else {}
        for name in keys.keys() if keys else []:
            if not name.startswith("EA ") and name != "Basis":
                keys[name].value = 1.0 if name in names else 0.0


def _mouth(head):
    """(triangles of the head, which are the mouth's inside, which the lips', the opening's loop)."""
    from emotional_avatar.avatar import load_default_avatar

    avatar = load_default_avatar()
    triangles, polygon_of = avatar.head.triangulate()
    # the head around the mouth only (a ray that would leave this box meets the outer skin, or nothing, either way)
    v = avatar.head.vertices[triangles].mean(axis=1)
    near = (np.abs(v[:, 0]) < 0.7) & (v[:, 1] > 0.2) & (v[:, 1] < 1.6) & (v[:, 2] > 0.1)
    triangles, polygon_of = triangles[near], polygon_of[near]
    return (triangles, np.isin(polygon_of, avatar.mouth_polygons),
            np.isin(polygon_of, lip_polygons(avatar.head, avatar.mouth_polygons)),
            opening_rim(avatar.head, avatar.mouth_polygons))


def test_the_default_avatar_has_teeth_gums_and_a_tongue_bound_as_rigid_accessories(head):
    from emotional_avatar_extension.operators.adapters.accessory_binding import accessories_of, follower_for
    from emotional_avatar_extension.operators.adapters.accessories import motion_of

    parts = _parts(head)
    assert set(parts.values()) <= set(accessories_of(head))
    for name, obj in parts.items():
        assert motion_of(obj) == "rigid"
        assert follower_for(obj).motion == "rigid"
        keys = obj.data.shape_keys.key_blocks
        assert {"EA happy", "EA surprised", "EA live", "jawOpen"} <= set(keys.keys())     # set-up's keys
        assert obj.modifiers.get("EA Head Turn") is not None                           # and the head turn's hook
        slots = [m.name for m in obj.data.materials]
        assert slots == (["Avatar Tongue"] if name == "Tongue" else ["Avatar Teeth", "Avatar Gums"])
    teeth = parts["Upper Teeth"].data.materials[0]
    assert min(teeth.diffuse_color[:3]) > 0.6 and teeth.diffuse_color[0] > teeth.diffuse_color[2]   # off-white
    mouth = next(m for m in head.data.materials if m.name.startswith("Avatar Mouth"))
    assert 0.03 < max(mouth.diffuse_color[:3]) < 0.2            # dark, and not black (test_avatar_operator renders it)


def test_the_jaw_carries_the_lower_teeth_and_tongue_and_the_skull_the_upper_teeth(head):
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar

    parts = _parts(head)
    live = LiveAvatar(head)
    rest = {name: evaluated_vertices(obj) for name, obj in parts.items()}
    _pose(head, live, ("jawOpen",))
    moved = {name: np.linalg.norm(evaluated_vertices(obj) - rest[name], axis=1) for name, obj in parts.items()}
    chin = head.data.shape_keys.key_blocks["jawOpen"]
    face_motion = np.linalg.norm(np.array([p.co for p in chin.points]) - np.array([v.co for v in head.data.vertices]),
                                 axis=1).max()
    assert moved["Upper Teeth"].max() < 1e-4
    for name in ("Lower Teeth", "Tongue"):          # they swing down about the jaw's hinge: the front most
        assert moved[name].max() > 0.5 * face_motion and moved[name].mean() > 0.2 * face_motion, name
    _pose(head, live, ("EA surprised",))
    opened = np.linalg.norm(evaluated_vertices(parts["Lower Teeth"]) - rest["Lower Teeth"], axis=1)
    assert opened.mean() > 0.02                                  # a surprise opens the jaw: the teeth go with it
    # rigid: the distances between the part's vertices stay as they were
    lower = evaluated_vertices(parts["Lower Teeth"])
    pick = np.arange(0, len(lower), 97)
    before = np.linalg.norm(rest["Lower Teeth"][pick, None] - rest["Lower Teeth"][None, pick], axis=-1)
    after = np.linalg.norm(lower[pick, None] - lower[None, pick], axis=-1)
    assert np.abs(after - before).max() < 1e-4


@pytest.mark.parametrize("names", [(), *((k,) for k in EA_KEYS), *ARKIT_KEYS], ids=lambda n: "+".join(n) or "neutral")
def test_nothing_pokes_through_the_lips_cheeks_or_chin(head, names):
    """Each tooth, gum and tongue vertex sees the mouth's inside first along the face's front (+Z: the bag
    behind the lips, the opening, or a lip curled over the opening seen from the air in front of it), outwards
    to the side (towards the cheek) and away from the occlusal plane (towards the chin or the palate)."""
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar

    triangles, inside, lips, rim = _mouth(head)
    _pose(head, LiveAvatar(head), names)
    face = evaluated_vertices(head)
    for name, obj in _parts(head).items():
        points = evaluated_vertices(obj)
        vertical = (0.0, 1.0, 0.0) if name == "Upper Teeth" else (0.0, -1.0, 0.0)
        side = np.stack([np.where(points[:, 0] < 0, -1.0, 1.0), np.zeros(len(points)), np.zeros(len(points))], axis=1)
        for what, direction in (("front", (0.0, 0.0, 1.0)), ("side", side), ("vertical", vertical)):
            ok = first_surface_inside_mouth(points, direction, face, triangles, inside, rim,
                                            lips if what == "front" else None)
            assert ok.all(), f"{name}: {int((~ok).sum())} of {len(ok)} vertices outside the mouth ({what}), " \
                             f"e.g. at {points[~ok][:3].round(3).tolist()}"


def _seen_from_the_front(head, obj, blockers) -> np.ndarray:
    """Which rays from a camera far in front of the face to the vertices of ``obj`` meet ``obj`` first (before
    the head or another part): how much of it is in sight."""
    from emotional_avatar.geometry.rays import nearest_hits

    points = evaluated_vertices(obj)
    camera = np.array([0.0, points[:, 1].mean(), 20.0])
    vertices, triangles, owner = [], [], []
    offset = 0
    for k, other in enumerate((obj, *blockers)):
        v = evaluated_vertices(other)
        vertices.append(v)
        triangles.append(_triangles(other) + offset)
        owner.append(np.full(len(triangles[-1]), k))
        offset += len(v)
    directions = points - camera
    distance = np.linalg.norm(directions, axis=1)
    hit, t, _ = nearest_hits(np.broadcast_to(camera, points.shape), directions / distance[:, None],
                        np.vstack(vertices), np.vstack(triangles))
    return (hit >= 0) & (np.concatenate(owner)[np.maximum(hit, 0)] == 0)


def test_a_grin_shows_the_upper_teeth_and_an_open_mouth_the_teeth_and_tongue(head):
    from emotional_avatar_extension.operators.adapters.live_avatar import LiveAvatar

    parts = _parts(head)
    live = LiveAvatar(head)
    others = lambda obj: [head, *(o for o in parts.values() if o is not obj)]   # noqa: E731
    seen = {}
    for pose in ((), ("EA happy",), ("jawOpen",)):
        _pose(head, live, pose)
        seen[pose] = {name: int(_seen_from_the_front(head, obj, others(obj)).sum()) for name, obj in parts.items()}
    print(seen)
    assert seen[("EA happy",)]["Upper Teeth"] >= 20 > seen[()]["Upper Teeth"] / 2
    assert seen[("jawOpen",)]["Upper Teeth"] >= 20
    assert seen[("jawOpen",)]["Lower Teeth"] >= 20
    assert seen[("jawOpen",)]["Tongue"] >= 20
