"""Avatar Set-up and the EA expression keys on heads the project never saw (issue 14, "a face that reads").

Six heads are made by code from the default avatar (tests/heads/foreign.py): voxel-remeshed (closed mouth),
decimated and subdivided to ~70k vertices, reshaped and stored Z-up in metres, a slit mouth with loose
eyeballs and teeth, centimetres Y-up, and a face-only mask. Each is set up through the operator once per
module; every EA key at 1.0 alone is then measured (emotional_avatar.deform.quality) and its mouth rendered
into build/foreign_heads/<head>/ (sheet.png: rest, then the keys in EXPRESSION_KEYS order; sheet_eyes.png the
eyes and brows the same way).

The issue's bounds: no inverted triangle, the lips never cross, the neck cut moves under 0.5 mm. Two more
bounds, from what the base mesh's own artists made (its 52 ARKit face units at 1.0 on the default head):
- the worst edge stretch around the mouth stays within 4.0: their widest-open jaw (jawOpen) stretches a
  mouth edge 3.67 times; a key beyond that tears the mouth;
- the back of the head moves under 1 mm: none of their units moves it at all (0.0 mm), and no facial
  muscle reaches the skull behind the ears.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import bpy

from heads.foreign import HEAD_NAMES, build_head, unit_metres
from heads.measure import EXPRESSION_KEYS, HeadSetup, KeyMeasures, measure_key, set_up, stray_lip_handles
from emotional_avatar.handles import HANDLE_LANDMARKS
from testdata import ROOT

OUT = ROOT / "build" / "foreign_heads"
NECK_MM = 0.5
MOUTH_STRETCH = 4.0
BACK_MM = 1.0


@dataclass
class Result:
    head: HeadSetup
    keys: dict[str, KeyMeasures]
    closeups: list
    eye_closeups: list


@pytest.fixture(scope="module")
def heads(ext):
    """Every foreign head built, set up and measured once; close-ups rendered (others hidden)."""
    from heads.closeups import render_closeups

    bpy.ops.wm.read_factory_settings(use_empty=True)
    results = {}
    for name in HEAD_NAMES:
        for other in results.values():
            other.head.obj.hide_render = True
        obj = build_head(name)
        head = set_up(obj, unit_metres(obj))
        keys = {key: measure_key(head, key) for key in EXPRESSION_KEYS}
        results[name] = Result(head, keys, render_closeups(head, OUT / name),
                               render_closeups(head, OUT / name, "eyes"))
    return results


def _failures(result: Result, bad) -> dict[str, object]:
    return {key: bad(m) for key, m in result.keys.items() if bad(m)}


# -- the heads are what they claim to be ---------------------------------------------------------------

def _lip_path_ratio(head: HeadSetup) -> float:
    """Shortest path along the mesh from the upper to the lower inner lip (landmarks 13, 14), over their
    straight distance: ~1 across a closed mouth, large when the path must go round an opening."""
    from scipy.sparse.csgraph import dijkstra

    from emotional_avatar.deform.regions import edge_graph

    a, b = head.handle_of[13], head.handle_of[14]
    path = dijkstra(edge_graph(len(head.rest), head.triangles, head.rest), indices=a)[b]
    return path / np.linalg.norm(head.rest[a] - head.rest[b])


def test_the_heads_are_foreign(heads):
    """Each head differs from the default avatar the way its name says (so the checks test something)."""
    from emotional_avatar.deform.quality import boundary_loops
    from emotional_avatar.deform.regions import components

    counts = {name: len(r.head.rest) for name, r in heads.items()}
    remeshed = heads["remeshed"].head
    assert counts["remeshed"] not in (4328, counts["dense"]) and len(boundary_loops(remeshed.triangles)) == 1
    # closed vs open mouth: set-up found the remeshed lips joined (and cut them: now their handles are two
    # copies of one point), the centimetre head's apart
    assert _cut_info(remeshed.obj) is not None and 3 < _lip_path_ratio(heads["centimetres"].head)
    assert 60_000 < counts["dense"] < 80_000
    slit = heads["slit"].head
    assert len(np.unique(components(len(slit.rest), slit.triangles))) >= 6    # skin, 2 eyes, 2 rows of teeth, tongue
    slit_width = np.linalg.norm(slit.rest[slit.handle_of[61]] - slit.rest[slit.handle_of[291]])
    assert any(np.linalg.norm(slit.rest[loop].mean(axis=0) - slit.frame.origin) < 0.3 * slit_width
               for loop in boundary_loops(slit.triangles))                     # the lips end at an open slit
    cm = heads["centimetres"].head
    assert 20 < np.ptp(cm.rest[:, 1]) < 35 and abs(cm.obj.matrix_world.to_scale().x - 0.01) < 1e-6   # cm, Y up
    reshaped = heads["reshaped"].head
    assert np.ptp(reshaped.rest[:, 2]) > np.ptp(reshaped.rest[:, 1])          # Z up in the data, metres
    mask = heads["mask"].head
    assert len(mask.back) == 0 and len(mask.neck) > 40                        # an outer edge, no skull


@pytest.mark.parametrize("name", HEAD_NAMES)
def test_set_up_finds_the_face(heads, name):
    head = heads[name].head
    assert head.rays_missed <= 10
    assert 0.0 <= head.fixed_fraction < 1.0
    for m in heads[name].keys.values():
        assert m.face_mm > 1.0            # every key moves the face (set-up did not write empty keys)


# -- the bounds ------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", HEAD_NAMES)
def test_no_inverted_triangle(heads, name):
    """The mask folded 2 triangles inside the lower lip's corners in 'EA detail mouth open' at the default
    stiffness (its mouth bag, cut off behind the lips, carries them 3 mm less far): set-up now fits it again
    with a stiffer shell (emotional_avatar/animation/fold_free.py)."""
    bad = _failures(heads[name], lambda m: m.inverted and f"{m.inverted} ({m.inverted_mouth} around the mouth)")
    assert not bad, f"{name}: inverted triangles per key {bad}"


def test_only_a_head_that_folds_is_stiffened(heads):
    """The default weights stand on every head whose keys fold nothing with them: only the mask's changed."""
    read_rig = _blender("operators.adapters.rig").read_rig
    stiffness = {name: read_rig(r.head.obj).ks for name, r in heads.items()}
    assert {name: ks for name, ks in stiffness.items() if ks != 0.1} == {"mask": 0.2}


#: face-oval points on the silhouette: a grazing ray moves them by centimetres for a pixel of FaceMesh error
SILHOUETTE = (234, 454, 162, 389, 132, 361, 172, 397)
#: every head here is symmetric (the remeshed one's vertices mirror through a plane no vertex lies on): its
#: handle pairs mirror each other within this share of the face height (1.5 mm on the remeshed face)
MIRROR_PAIR_SHARE = 0.01


@pytest.mark.parametrize("name", HEAD_NAMES)
def test_handle_pairs_mirror_each_other_on_a_symmetric_surface(heads, name):
    """The remeshed head's mirror plane was fitted 1.1 degrees off, so its handles were not symmetrised: two
    right-brow handles landed 4.1 mm apart (7.7 on the left), and "EA angry" folded the skin between them."""
    from emotional_avatar.deform import quality
    from emotional_avatar.handles.refine import MIRROR_PAIRS

    head = heads[name].head
    point = {k: head.rest[v] for k, v in head.handle_of.items()}
    normal = quality.face_frame(point).right
    offset = np.median([(point[r] + point[l]) @ normal / 2 for r, l in MIRROR_PAIRS])
    height = np.linalg.norm(point[10] - point[152])
    error = {(r, l): float(np.linalg.norm(point[r] - 2 * (point[r] @ normal - offset) * normal - point[l]) / height)
             for r, l in MIRROR_PAIRS if r not in SILHOUETTE}
    bad = {pair: round(e, 3) for pair, e in error.items() if e > MIRROR_PAIR_SHARE}
    assert not bad, f"{name}: handle pairs off each other's mirror image (share of the face height) {bad}"


@pytest.mark.parametrize("name", HEAD_NAMES)
def test_the_inner_lip_handles_sit_on_the_lips(heads, name):
    """Each inner-lip handle within 0.6 mouth widths of the mouth's centre (else the lip check skips its pair)."""
    stray = stray_lip_handles(heads[name].head)
    assert not stray, f"{name}: inner-lip pairs off the lips (upper, lower landmark, mm from the mouth) {stray}"


@pytest.mark.parametrize("name", HEAD_NAMES)
def test_the_lips_never_cross(heads, name):
    bad = _failures(heads[name], lambda m: round(m.lip_gap_mm, 2) if m.lips_cross else None)
    assert not bad, f"{name}: smallest inner-lip gap (mm, upper over lower) where the lips cross {bad}"


@pytest.mark.parametrize("name", [n for n in HEAD_NAMES if n != "mask"])
def test_the_neck_cut_stays_still(heads, name):
    """The mask has no neck: its rim is the face's outline, carrying the jaw's and forehead's handles."""
    bad = _failures(heads[name], lambda m: round(m.neck_mm, 2) if m.neck_mm >= NECK_MM else None)
    assert not bad, f"{name}: neck cut motion (mm) over {NECK_MM} mm {bad}"


def test_no_inverted_triangle_around_the_mouth(heads):
    """The remeshed head's closed mouth, cut open by set-up, folds nothing in any key (before the cut:
    36 triangles in 'EA detail mouth open', 12 in 'EA surprised')."""
    bad = _failures(heads["remeshed"], lambda m: m.inverted_mouth)
    assert not bad, f"remeshed: inverted triangles around the mouth per key {bad}"


# -- a closed mouth is cut open (operators/mouth_cut.py, emotional_avatar/mesh/closed_mouth.py) --------------

def _blender(name):
    from emotional_avatar.cli.blender_layer import import_blender_module

    return import_blender_module(name)


def _cut_info(obj):
    import json

    text = obj.get(_blender("operators.adapters.mouth_cut").MOUTH_CUT_PROP)
    return None if text is None else json.loads(text)


@pytest.mark.parametrize("name", HEAD_NAMES)
def test_only_a_closed_mouth_is_cut(heads, name):
    """Set-up cuts the remeshed head's lips (one surface) and no other head's (their mouths are open)."""
    assert (_cut_info(heads[name].head.obj) is not None) == (name == "remeshed")


def test_the_cut_mouth_has_two_lips_and_a_dark_bag(heads):
    from emotional_avatar.deform.quality import LOWER_INNER_LIP, UPPER_INNER_LIP

    head = heads["remeshed"].head
    info = _cut_info(head.obj)
    line, lower = set(info["lip_line"]), set(info["lower_edge"])
    assert all(head.handle_of[k] in line for k in UPPER_INNER_LIP)
    assert all(head.handle_of[k] in lower for k in LOWER_INNER_LIP)
    rig = _blender("operators.adapters.rig").read_rig(head.obj)
    bag = np.array([f[0] for f in info["followers"]])
    assert len(bag) == info["bag_vertices"] and not np.isin(rig.fixed_vertices, [*bag, *line, *lower]).any()
    mesh = head.obj.data
    index = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("material_index", index)
    dark = [k for k, m in enumerate(mesh.materials) if m is not None and m.name.startswith("Avatar Mouth")]
    assert len(dark) == 1 and max(m.diffuse_color[0] for m in mesh.materials if m is not None) < 0.1
    in_bag = np.array([all(v in set(bag.tolist()) | line | lower for v in p.vertices) for p in mesh.polygons])
    assert in_bag.sum() > 0 and (index[in_bag] == dark[0]).all() and (index[~in_bag] != dark[0]).all()
    assert len(head.back) and not np.isin(head.neck, bag).any()


# -- bounds from the base mesh's own face units (see the module docstring) -------------------------------

@pytest.mark.parametrize("name", HEAD_NAMES)
def test_the_mouth_does_not_tear(heads, name):
    bad = _failures(heads[name], lambda m: round(m.mouth_stretch, 2) if m.mouth_stretch > MOUTH_STRETCH else None)
    assert not bad, f"{name}: worst edge stretch around the mouth over {MOUTH_STRETCH} {bad}"


@pytest.mark.parametrize("name", HEAD_NAMES)
def test_the_back_of_the_head_stays_still(heads, name):
    bad = _failures(heads[name], lambda m: round(m.back_mm, 2) if m.back_mm >= BACK_MM else None)
    assert not bad, f"{name}: back-of-head motion (mm) over {BACK_MM} mm {bad}"


# -- the close-ups exist and show the mouth moving -----------------------------------------------------

@pytest.mark.parametrize("name", HEAD_NAMES)
def test_closeups_show_the_mouth(heads, name):
    import cv2

    rest, *keyed, sheet = [cv2.imread(str(p)).astype(float) for p in heads[name].closeups]
    assert rest.shape == (384, 384, 3) and sheet.shape == (384, 384 * (1 + len(EXPRESSION_KEYS)), 3)
    assert rest[150:234, 150:234].std() > 3             # the mouth is in the frame, shaded, not background
    opened = keyed[EXPRESSION_KEYS.index("EA detail mouth open")]
    assert np.abs(opened - rest).mean() > 1.0           # and it visibly moves


@pytest.mark.parametrize("name", HEAD_NAMES)
def test_closeups_show_the_eyes_and_brows(heads, name):
    """sheet_eyes.png: both eyes and brows, where "EA angry" lowers and knits the brows."""
    import cv2

    rest, *keyed, sheet = [cv2.imread(str(p)).astype(float) for p in heads[name].eye_closeups]
    assert sheet.shape == (384, 384 * (1 + len(EXPRESSION_KEYS)), 3)
    assert rest[100:284, 40:344].std() > 3              # the eyes are in the frame, shaded
    angry = keyed[EXPRESSION_KEYS.index("EA angry")]
    assert np.abs(angry - rest).mean() > 1.0


# -- set-up on a fresh remeshed head (last: these reset the scene the heads above live in) ------------

def _fresh_remeshed():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj = build_head("remeshed")
    for other in bpy.context.view_layer.objects:
        other.select_set(False)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def test_the_cut_keeps_the_users_shape_keys_groups_and_uvs(ext):
    """A user's shape key, vertex group and UV layer survive the cut: the copies of the lip vertices carry
    their originals' key offsets and weights, the bag sits at rest in every key and in no group. Set-up
    run again cuts nothing more."""
    obj = _fresh_remeshed()
    n = len(obj.data.vertices)
    obj.shape_key_add(name="Basis", from_mix=False)
    user = obj.shape_key_add(name="User shift", from_mix=False)
    co = np.empty(n * 3, dtype=np.float32)
    user.points.foreach_get("co", co)
    shift = np.zeros((n, 3), dtype=np.float32)
    shift[:, 0] = np.linspace(0.0, 0.01, n)                        # a different offset per vertex
    user.points.foreach_set("co", (co.reshape(-1, 3) + shift).ravel())
    group = obj.vertex_groups.new(name="User group")
    weights = np.linspace(0.1, 0.9, n)
    for v in range(n):
        group.add([v], float(weights[v]), 'REPLACE')
    obj.data.uv_layers.new(name="UVMap")
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
    info = _cut_info(obj)
    assert info is not None and len(obj.data.vertices) == n + info["added_vertices"]
    offsets = _blender("operators.adapters.rig_setup").face_key_offsets(obj)["User shift"]
    originals, copies = np.array(info["lip_line"][1:-1]), np.array(info["lower_edge"])
    assert len(originals) == len(copies)
    assert np.allclose(offsets[:n], shift, atol=1e-6)
    assert np.allclose(offsets[copies], shift[originals], atol=1e-6)
    bag = np.array([f[0] for f in info["followers"]])
    assert np.abs(offsets[bag]).max() < 1e-6
    gi = obj.vertex_groups["User group"].index
    weight_of = lambda v: next((g.weight for g in obj.data.vertices[int(v)].groups if g.group == gi), None)  # noqa: E731
    assert all(abs(weight_of(c) - weights[o]) < 1e-6 for c, o in zip(copies, originals))
    assert all(weight_of(b) is None for b in bag)
    assert len(obj.data.uv_layers["UVMap"].data) == len(obj.data.loops)
    mesh = _blender("operators.adapters.meshes").polymesh_from_mesh(obj.data)
    from emotional_avatar.mesh.closed_mouth import _polygon_edges

    edges, _ = _polygon_edges(mesh)
    assert len(np.unique(edges, axis=0)) == len(edges)            # wound alike, manifold after the cut

    count = len(obj.data.vertices)
    assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}         # again: the mouth is open now
    assert len(obj.data.vertices) == count
    handles = dict(zip(HANDLE_LANDMARKS.tolist(), _blender("operators.adapters.rig").read_rig(obj).handle_vertices.tolist()))
    assert all(handles[k] in set(info["lip_line"]) for k in (81, 82, 13, 312, 311))
    assert all(handles[k] in set(copies.tolist()) for k in (178, 87, 14, 317, 402))
    assert not set(handles.values()) & set(bag.tolist())


def test_the_option_off_leaves_a_closed_mouth_closed(ext):
    obj = _fresh_remeshed()
    n = len(obj.data.vertices)
    assert bpy.ops.avatar.setup_avatar(open_closed_mouth=False) == {'FINISHED'}
    assert len(obj.data.vertices) == n and _cut_info(obj) is None


def test_a_failed_set_up_leaves_the_mesh_uncut(ext, monkeypatch):
    obj = _fresh_remeshed()
    n, polygons = len(obj.data.vertices), len(obj.data.polygons)
    rig = _blender("operators.setup")           # where Avatar Set-up calls it

    def broken(*args, **kwargs):
        raise RuntimeError("the basis failed")
    monkeypatch.setattr(rig, "compute_setup", broken)
    with pytest.raises(RuntimeError, match="the basis failed"):
        bpy.ops.avatar.setup_avatar()
    assert (len(obj.data.vertices), len(obj.data.polygons)) == (n, polygons)
    assert _cut_info(obj) is None and len(obj.data.materials) == 0


# -- a coarse head: lips whose inner edge zigzags (tests/heads/foreign.py, "collapsed") ------------------------

#: FaceMesh's inner-lip landmarks from the subject's right to the left (upper, lower)
INNER_LIPS_ACROSS = ((81, 82, 13, 312, 311), (178, 87, 14, 317, 402))


@pytest.fixture(scope="module")
def collapsed(ext):
    """The default head subdivided once and collapse-decimated to ~6k vertices, set up (others hidden)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj = build_head("collapsed")
    head = set_up(obj, unit_metres(obj))
    return Result(head, {key: measure_key(head, key) for key in EXPRESSION_KEYS}, [], [])


def test_inner_lip_handles_keep_their_order_on_a_coarse_lip(collapsed):
    """Its lower lip's inner edge has no vertex within 4 mm of the middle: two lower-lip rays chose the same arc
    vertex and the middle handle (landmark 14) went to the next free one, 8 mm to the side beside 402, and
    "EA sad" folded 23 triangles. A ray that passes that far from its arc takes its own lip's skin instead."""
    head = collapsed.head
    width = np.linalg.norm(head.rest[head.handle_of[61]] - head.rest[head.handle_of[291]])
    for lip in INNER_LIPS_ACROSS:
        across = [(head.rest[head.handle_of[k]] - head.frame.origin) @ head.frame.right for k in lip]
        assert np.all(np.diff(across) > 0.05 * width), f"{lip}: out of order or bunched across the mouth {across}"
    for middle in (13, 14):
        offset = (head.rest[head.handle_of[middle]] - head.frame.origin) @ head.frame.right
        assert abs(offset) < 0.1 * width, f"landmark {middle} is {offset / width:.2f} mouth widths off the middle"


def test_a_coarse_head_folds_nothing_but_its_open_mouth(collapsed):
    bad = _failures(collapsed, lambda m: m.inverted or None)
    assert set(bad) <= {"EA detail mouth open"}, f"collapsed: inverted triangles per key {bad}"


@pytest.mark.xfail(strict=True, reason="the collapse-decimated head's open mouth folds 3 triangles at its corners "
                   "(at ks 0.2; 4 at 0.1), where its zigzag inner edge meets the outer skin (issue 14, unmet)")
def test_a_coarse_heads_open_mouth_folds_nothing(collapsed):
    assert collapsed.keys["EA detail mouth open"].inverted == 0


def test_set_up_says_when_it_stiffened_and_what_still_folds(ext):
    from emotional_avatar.animation.fold_free import FoldFreeFit

    rig_ops = _blender("operators.adapters.rig_setup")
    rig = rig_ops.AvatarRig(np.zeros(100, dtype=np.int64), np.zeros(0, dtype=np.int64), 100, "x", ks=0.2)
    fit = FoldFreeFit(rig, None, {}, 0.1, {"EA detail mouth open": 4}, {"EA detail mouth open": 3})
    (level, stiffened), (warn, still) = rig_ops._fold_notes(fit)
    assert level == "INFO" and "ks 0.1" in stiffened and "ks 0.2" in stiffened and "'EA detail mouth open' 4" in stiffened
    assert warn == "WARNING" and "'EA detail mouth open' 3" in still and rig_ops.FIXED_GROUP in still
    assert "Show Handle Markers" in still
    assert rig_ops._fold_notes(FoldFreeFit(rig_ops.AvatarRig(np.zeros(100, dtype=np.int64), np.zeros(0, dtype=np.int64),
                                                              100, "x"), None, {}, 0.1, {}, {})) == []
