"""Emotional templates in the core: built-in drawings, user templates and their checks, UV islands, alignment."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from testdata import ROOT

from emotional_avatar.errors import InvalidInputError
from emotional_avatar.handles.layout import HANDLE_LANDMARKS
from emotional_avatar.mesh import PolyMesh
from emotional_avatar.templates import (BUILTIN_DRAWINGS, Template, align_template, builtin_template,
                                        load_user_template, save_template)
from emotional_avatar.templates.avatar import default_handle_vertices
from emotional_avatar.templates.builtin import FEATURE_LANDMARKS
from emotional_avatar.templates.canonical import canonical_points
from emotional_avatar.templates.uv import handle_uvs, uv_islands
from templatedata import cylindrical_copy, face_vertices, handles_off_the_face_island, reshaped_copy, vertex_uvs


@pytest.fixture(scope="module")
def head():
    from emotional_avatar.avatar import load_default_avatar

    return load_default_avatar().head


@pytest.fixture(scope="module")
def handles(head):
    return default_handle_vertices(head.n_vertices)


# -- built-in set ---------------------------------------------------------------------------------
HUES = {"kumadori": (0, 1), "tears": (2, 0), "blush": (0, 2), "eye rings": None}   # (stronger, weaker) channel


@pytest.mark.parametrize("name", list(BUILTIN_DRAWINGS))
def test_builtin_templates_are_paint_on_the_face(name):
    t = builtin_template(name)
    assert t.image.shape == (1024, 1024, 4) and t.image.dtype == np.uint8
    alpha = t.image[..., 3] / 255.0
    painted = alpha > 0.5
    assert 0.01 < painted.mean() < 0.25, "paint covers a plausible part of the canvas"
    assert set(t.points) == set(FEATURE_LANDMARKS) <= set(HANDLE_LANDMARKS.tolist())
    # paint sits on the face: inside the face oval's bounding box, and it is two-sided (mirror-like)
    oval = np.array([canonical_points()[lm] for lm in (10, 152, 234, 454)])
    ys, xs = np.nonzero(painted)
    assert xs.min() >= oval[:, 0].min() - 20 and xs.max() <= oval[:, 0].max() + 20
    assert ys.min() >= oval[:, 1].min() - 60 and ys.max() <= oval[:, 1].max() + 20     # flames reach the hairline
    centre = canonical_points()[168][0]
    left, right = (xs < centre).sum(), (xs > centre).sum()
    assert 0.7 < left / right < 1.4
    if HUES[name]:
        hi, lo = HUES[name]
        rgb = t.image[painted][:, :3].astype(float)
        assert rgb[:, hi].mean() > rgb[:, lo].mean() + 40, f"{name} has its colour"


def test_templates_differ_from_each_other():
    alphas = {n: builtin_template(n).image[..., 3] > 128 for n in BUILTIN_DRAWINGS}
    names = list(alphas)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            iou = (alphas[a] & alphas[b]).sum() / (alphas[a] | alphas[b]).sum()
            assert iou < 0.3, (a, b, iou)


# -- user templates -------------------------------------------------------------------------------
def _user_files(tmp_path, image=None, points=None):
    t = builtin_template("blush")
    image_path = tmp_path / "mine.png"
    save_template(Template("mine", t.image if image is None else image, t.points, "happy"), image_path)
    if points is not None:
        image_path.with_suffix(".json").write_text(points)
    return image_path


def test_user_template_round_trip(tmp_path):
    path = _user_files(tmp_path)
    loaded = load_user_template(path)
    original = builtin_template("blush")
    assert np.array_equal(loaded.image, original.image)
    assert loaded.emotion == "happy" and set(loaded.points) == set(original.points)
    assert max(np.abs(loaded.points[k] - original.points[k]).max() for k in original.points) < 1e-3


def test_user_template_without_alpha_is_refused(tmp_path):
    path = tmp_path / "flat.png"
    cv2.imwrite(str(path), np.full((64, 64, 3), 200, np.uint8))
    path.with_suffix(".json").write_text(json.dumps({"points": {"1": [3, 3]}}))
    with pytest.raises(InvalidInputError, match="no alpha channel"):
        load_user_template(path)


@pytest.mark.parametrize("text, message", [
    ("{not json", "not valid JSON"),
    (json.dumps({"format": "something.else", "points": {}}), "unknown format"),
    (json.dumps({"points": {"1": [10, 10], "33": [20, 10]}}), "at least 6"),
    (json.dumps({"points": {str(k): [10 + k, 20] for k in (1, 33, 263, 61, 291, 152)}}), "one line"),
    (json.dumps({"points": {"5": [1, 1]}}), "not one of the 100 handle landmarks"),
    (json.dumps({"points": {"1": [5000, 10]}}), "outside"),
    (json.dumps({"points": {"1": "left"}}), "is not"),
    (json.dumps({"emotion": "bored", "points": {}}), "emotion 'bored'"),
])
def test_bad_points_json_is_refused_with_a_clear_message(tmp_path, text, message):
    with pytest.raises(InvalidInputError, match=message):
        load_user_template(_user_files(tmp_path, points=text))


def test_missing_and_transparent_user_templates(tmp_path):
    with pytest.raises(InvalidInputError, match="not found"):
        load_user_template(tmp_path / "nothing.png")
    path = _user_files(tmp_path)
    path.with_suffix(".json").unlink()
    with pytest.raises(InvalidInputError, match="points not found"):
        load_user_template(path)
    with pytest.raises(InvalidInputError, match="fully transparent"):
        load_user_template(_user_files(tmp_path, image=np.zeros((64, 64, 4), np.uint8)))


# -- UV islands -----------------------------------------------------------------------------------
def test_islands_split_at_seams_and_the_face_island_wins():
    # a strip of three quads; the middle/right quads share vertices 2 and 3 in 3D but not in UV
    v = np.array([[x, y, 0.0] for x in range(4) for y in range(2)], float)     # vertex 2x + y
    quads = [[0, 2, 3, 1], [2, 4, 5, 3], [4, 6, 7, 5]]
    uv_of = {0: (0, 0), 1: (0, 1), 2: (1, 0), 3: (1, 1), 4: (2, 0), 5: (2, 1), 6: (3, 0), 7: (3, 1)}
    uvs = np.array([uv_of[i] for q in quads for i in q], float) / 10
    uvs[4:8] += [0.5, 0.0]                                  # the middle quad is cut out on its own island
    uvs[8:12] += [0.5, 0.0]                                 # ... joined with the right quad
    mesh = PolyMesh.from_polygons(v, quads, corner_uvs=uvs)
    islands = uv_islands(mesh)
    assert islands[1] == islands[2] != islands[0]
    where = handle_uvs(mesh, [2, 3, 4, 5, 6, 0])             # 2 and 3 are on both islands
    assert where.island == islands[1]
    assert where.multi_island.tolist() == [True, True, False, False, False, False]
    assert np.allclose(where.uv[0], [0.6, 0.0]) and np.isnan(where.uv[5]).all()


def test_mesh_without_uvs_is_refused(head, handles):
    bare = PolyMesh(head.vertices, head.loop_starts, head.loop_totals, head.corner_verts)
    with pytest.raises(InvalidInputError, match="no UV map"):
        align_template(builtin_template("tears"), bare, handles)


# -- alignment ------------------------------------------------------------------------------------
def _dots_template(radius=7) -> Template:
    """One opaque dot on each feature point: the alignment's landing error can be measured."""
    image = np.zeros((1024, 1024, 4), np.uint8)
    points = {lm: canonical_points()[lm] for lm in FEATURE_LANDMARKS}
    for x, y in points.values():
        cv2.circle(image, (int(round(x * 16)), int(round(y * 16))), radius * 16, (255, 255, 255, 255), -1,
                   cv2.LINE_AA, shift=4)
    return Template("dots", image, points)


@pytest.mark.parametrize("layout", ["makehuman", "cylindrical", "reshaped"])
def test_feature_points_land_on_their_handles(head, handles, layout):
    mesh = {"makehuman": lambda m: m, "cylindrical": cylindrical_copy, "reshaped": reshaped_copy}[layout](head)
    aligned = align_template(_dots_template(), mesh, handles, size=1024, holdout=True)
    report = aligned.report
    assert report["points_used"] >= 40 and report["feature_error_px"] < 1.0
    alpha = (aligned.image[..., 3] > 128).astype(np.uint8)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(alpha)
    errors, missing, edge_on = [], [], []
    for lm, expected in aligned.points.items():
        if lm not in FEATURE_LANDMARKS:
            continue
        x, y = int(expected[0]), int(expected[1])
        around = labels[max(y - 2, 0):y + 3, max(x - 2, 0):x + 3]
        if around.max() == 0:            # hidden by a fold of the unwrap (the surface in front wins)
            missing.append(lm)
            continue
        label = np.bincount(around[around > 0]).argmax()
        error = np.linalg.norm(centroids[label] + 0.5 - expected) if stats[label, 4] < 2000 else np.nan
        (edge_on if lm in report["edge_on"] else errors).append(error)
    # a cylindrical projection folds at the eyelids: there the surface in front wins and a few dots hide;
    # on MakeHuman's own unwrap none may (handles on the lid's inner rim steer from the visible lid: stand-ins)
    assert len(missing) <= (0 if layout == "makehuman" else 4), missing
    # dots on the face oval's silhouette (skin seen edge-on, no visible skin next to the handle) are cut
    # where the surface turns away and stretched round the side: their visible part's centroid is not on
    # the handle however well the point lands (361 on the default head: 14.4 / 8.4 / 2.6 px for dots of
    # radius 7 / 4 / 2 template px, while the texel at the handle looks up the feature point, < 1 px).
    # They are painted (not missing, above) but left out of the centroid statistics.
    oval_sides = {389, 454, 361, 397, 172, 132, 234, 162}
    assert set(report["edge_on"]) <= oval_sides, report["edge_on"]
    errors = np.array(errors)
    separate = errors[~np.isnan(errors)]          # dots that stayed apart: their centre is measurable
    assert len(separate) >= 25, len(separate)
    assert np.median(separate) < 1.5 and np.percentile(separate, 90) < 3.0, np.sort(separate)


def test_paint_only_on_the_surface_and_seams_are_handled(head, handles):
    # the default head's handles are all on the face island (some on its seam with the eye sockets); two
    # are moved into the sockets, another island, as a raycast through a lid's margin can put them
    handles = handles_off_the_face_island(head, handles)
    aligned = align_template(builtin_template("kumadori"), head, handles)
    where = handle_uvs(head, handles)
    assert where.multi_island.sum() >= 1 and (~where.on_island).sum() >= 2, "handles at seams and off the face island"
    assert aligned.report["points_used"] == len(FEATURE_LANDMARKS), "handles off the face island still steer the warp"
    # texels that no triangle of the UV map covers (gaps between islands) carry no paint
    from emotional_avatar.templates.uv import island_triangles_uv

    h, w = aligned.image.shape[:2]
    covered = np.zeros((h, w), np.uint8)
    for island in np.unique(where.islands):
        tris = island_triangles_uv(head, where.islands, island)
        polys = np.round(aligned.uv_to_pixel(tris.reshape(-1, 2)).reshape(-1, 3, 2)).astype(np.int32)
        cv2.fillPoly(covered, list(polys), 1)
    gaps = ~cv2.dilate(covered, np.ones((9, 9), np.uint8)).astype(bool)
    assert gaps.sum() > 1000, "the face box holds gaps between islands"
    assert aligned.image[..., 3][gaps].max() == 0
    assert (aligned.image[..., 3] > 128).sum() > 5000


def _agreement(mesh_a, tex_a, mesh_b, tex_b, handles):
    """Per face vertex: alpha of texture A at A's UVs vs texture B at B's UVs."""
    verts = face_vertices(mesh_a, handles)
    uv_a = vertex_uvs(mesh_a, verts, handle_uvs(mesh_a, handles))
    uv_b = vertex_uvs(mesh_b, verts, handle_uvs(mesh_b, handles))
    ok = ~np.isnan(uv_a[:, 0]) & ~np.isnan(uv_b[:, 0])
    a, b = tex_a.sample(uv_a[ok]), tex_b.sample(uv_b[ok])
    return ok.sum(), a, b


@pytest.mark.parametrize("name, make", [("kumadori", cylindrical_copy), ("tears", cylindrical_copy),
                                        ("kumadori", reshaped_copy), ("eye rings", reshaped_copy)])
def test_one_template_paints_the_same_vertices_on_a_differently_unwrapped_head(head, handles, name, make):
    """Same template, other UV layout (and, reshaped, other face proportions): the same face vertices get paint."""
    other = make(head)
    tex_a = align_template(builtin_template(name), head, handles)
    tex_b = align_template(builtin_template(name), other, handles)
    n, a, b = _agreement(head, tex_a, other, tex_b, handles)
    assert n > 600
    painted_a, painted_b = a[:, 3] > 0.5, b[:, 3] > 0.5
    iou = (painted_a & painted_b).sum() / (painted_a | painted_b).sum()
    if make is cylindrical_copy:               # same surface: the same vertices, up to texel resampling
        assert painted_a.sum() > 20 and iou > 0.85, iou
        assert np.corrcoef(a[:, 3], b[:, 3])[0, 1] > 0.9
    else:                                      # other proportions: paint follows the features, and in between
        assert painted_a.sum() > 20 and iou > 0.6, iou     # the spline interpolates (p90 shift ~12 canvas px)
        assert np.corrcoef(a[:, 3], b[:, 3])[0, 1] > 0.7


def test_a_texture_drawn_on_one_mesh_uvs_transfers_to_another(head, handles):
    """Paint made for the MakeHuman UV layout (its aligned texture, with handle pixels as feature points)
    works as a template for the cylindrically unwrapped head."""
    other = cylindrical_copy(head)
    on_a = align_template(builtin_template("kumadori"), head, handles)
    on_b = align_template(on_a.as_template(), other, handles)
    n, a, b = _agreement(head, on_a, other, on_b, handles)
    painted_a, painted_b = a[:, 3] > 0.5, b[:, 3] > 0.5
    iou = (painted_a & painted_b).sum() / (painted_a | painted_b).sum()
    # the UV-space drawing is steered by its handle pixels only (between them the two unwraps differ; the
    # pixels of handles on skin that turns away from the view are left out, ~70 remain), so the transfer is
    # looser than a template drawn on the canonical face (IoU > 0.9 above)
    assert iou > 0.6, iou
    red = painted_a & painted_b
    assert np.abs(a[red, :3] - b[red, :3]).mean() < 0.08, "colours survive the transfer"


def test_alignment_is_fast(head, handles):
    aligned = align_template(builtin_template("blush"), head, handles)
    assert aligned.report["seconds"] < 2.0


def test_the_templates_core_does_not_import_blender():
    import subprocess
    import sys

    code = ("import sys, emotional_avatar.templates as t; t.builtin_template('tears'); "
            "assert 'bpy' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=str(ROOT))
