"""Bindings: both rules, the selection matrix, persistence and validation of changed faces."""

import json

import numpy as np
import pytest

from emotional_avatar.accessories import Binding, Surface, bind, topology_hash
from emotional_avatar.deform import mesh_triangles
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import PolyMesh

from makehuman_head import head_cut


@pytest.fixture(scope="module")
def setup(makehuman_dir):
    _, head, _ = head_cut(makehuman_dir)
    surface = Surface(head.vertices, mesh_triangles(head))
    rng = np.random.default_rng(0)
    pick = rng.choice(head.n_vertices, 200, replace=False)
    # points hovering over the skin, off its vertices
    points = head.vertices[pick] + 0.03 * surface.normals[pick] + rng.normal(scale=0.02, size=(200, 3))
    return head, surface, points


@pytest.mark.parametrize("rule", ["vertex", "triangle"])
def test_targets_are_linear_in_the_face(setup, rule):
    head, surface, points = setup
    b = bind(head, surface, points, np.arange(200), 200, rule)
    u = np.random.default_rng(1).normal(size=(head.n_vertices, 3))
    moved = b.targets(head.vertices + u)
    np.testing.assert_allclose(moved - b.targets(head.vertices), b.selection_matrix() @ u, atol=1e-12)


def test_triangle_rule_is_exact_at_rest_and_vertex_rule_sits_on_normals(setup):
    head, surface, points = setup
    tri = bind(head, surface, points, np.arange(200), 200, "triangle")
    np.testing.assert_allclose(tri.targets(head.vertices), points, atol=1e-12)
    vert = bind(head, surface, points, np.arange(200), 200, "vertex")
    v = vert.face_vertices[:, 0]
    lift = vert.targets(head.vertices) - head.vertices[v]
    assert np.abs(np.cross(lift, surface.normals[v])).max() < 1e-12
    # the paper's rule moves points sideways by up to about an edge; barycentric does not move them
    assert 0 < np.linalg.norm(vert.targets(head.vertices) - points, axis=1).mean() < 0.1


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_round_trip(setup, tmp_path, suffix):
    head, surface, points = setup
    b = bind(head, surface, points, np.arange(5, 205), 300, "triangle")
    b.save(tmp_path / f"b{suffix}")
    loaded = Binding.load(tmp_path / f"b{suffix}")
    for field in ("accessory_vertices", "face_vertices", "weights", "offsets"):
        np.testing.assert_array_equal(getattr(loaded, field), getattr(b, field))
    assert (loaded.rule, loaded.face_topology, loaded.n_face_vertices) == (b.rule, b.face_topology, head.n_vertices)
    loaded.check_face(head)


def test_changed_face_is_reported_not_indexerror(setup):
    head, surface, points = setup
    b = bind(head, surface, points, np.arange(200), 200, "vertex")
    smaller, _ = head.submesh(np.arange(head.n_polygons) < head.n_polygons // 2)
    with pytest.raises(InvalidInputError, match="vertices"):
        b.check_face(smaller)
    with pytest.raises(InvalidInputError, match="vertices"):
        b.targets(smaller.vertices)
    # same vertex count, polygons rewired: the topology hash catches it
    rewired = PolyMesh(head.vertices, head.loop_starts, head.loop_totals, np.roll(head.corner_verts, 1))
    assert topology_hash(rewired) != topology_hash(head)
    with pytest.raises(InvalidInputError, match="topology"):
        b.check_face(rewired)
    # moving the vertices is fine: that is what following is for
    moved = PolyMesh(head.vertices + 0.1, head.loop_starts, head.loop_totals, head.corner_verts)
    b.check_face(moved)


def test_corrupt_files_raise(setup, tmp_path):
    head, surface, points = setup
    doc = bind(head, surface, points, np.arange(200), 200, "triangle").to_dict()
    cases = [dict(doc, face_vertices=[[0, 1, 10 ** 7]] * 200), dict(doc, rule="glue"), dict(doc, schema=99),
             {k: v for k, v in doc.items() if k != "weights"}, dict(doc, offsets=[[0, 0]] * 200),
             dict(doc, accessory_vertices=[-1] * 200)]
    for i, case in enumerate(cases):
        path = tmp_path / f"bad{i}.json"
        path.write_text(json.dumps(case))
        with pytest.raises(InvalidInputError):
            Binding.load(path)
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(InvalidInputError):
        Binding.load(tmp_path / "junk.json")
    np.savez(tmp_path / "pickled.npz", kind=np.array([{"a": 1}], dtype=object))
    with pytest.raises(InvalidInputError):
        Binding.load(tmp_path / "pickled.npz")
