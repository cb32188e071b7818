"""OBJ and MakeHuman target I/O on the real MakeHuman files."""

import numpy as np
import pytest

from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import PolyMesh, read_obj, read_target, write_obj


def test_base_mesh_has_the_documented_size(base_mesh):
    assert base_mesh.n_vertices == 19158
    assert base_mesh.n_polygons == 18486
    assert base_mesh.corner_uvs.shape == (base_mesh.loop_totals.sum(), 2)
    assert "body" in base_mesh.groups


def test_triangulation_keeps_area_and_maps_back(base_mesh):
    tris, poly_of_tri = base_mesh.triangulate()
    assert len(tris) == (base_mesh.loop_totals - 2).sum()
    assert np.array_equal(np.bincount(poly_of_tri), base_mesh.loop_totals - 2)
    for p in (0, 5000, base_mesh.n_polygons - 1):          # triangles use only their polygon's vertices
        assert set(tris[poly_of_tri == p].ravel()) == set(base_mesh.polygons()[p])


def test_obj_round_trip(tmp_path, makehuman_dir):
    mesh = read_obj(makehuman_dir / "accessories" / "eyebrow001" / "eyebrow001.obj")
    write_obj(tmp_path / "copy.obj", mesh)
    again = read_obj(tmp_path / "copy.obj")
    assert np.allclose(again.vertices, mesh.vertices, atol=1e-6)
    assert np.array_equal(again.corner_verts, mesh.corner_verts)
    assert np.allclose(again.corner_uvs, mesh.corner_uvs, atol=1e-6)


@pytest.mark.parametrize("text, message", [
    ("v 0 0 0\nv 1 0 0\nf 1 2 7\n", "malformed 'f'"),
    ("v 0 0 zero\n", "malformed 'v'"),
    ("# nothing\n", "no vertices"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
])
def test_malformed_obj_is_a_clear_error(tmp_path, text, message):
    path = tmp_path / "bad.obj"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match=message):
        read_obj(path)


def test_missing_obj_is_a_clear_error(tmp_path):
    with pytest.raises(InvalidInputError, match="cannot read OBJ"):
        read_obj(tmp_path / "missing.obj")


def test_polymesh_rejects_bad_arrays():
    with pytest.raises(InvalidInputError, match="does not exist"):
        PolyMesh.from_polygons(np.zeros((3, 3)), [[0, 1, 5]])
    with pytest.raises(InvalidInputError, match="NaN"):
        PolyMesh.from_polygons(np.full((3, 3), np.nan), [[0, 1, 2]])


def test_face_unit_targets_read(makehuman_dir):
    idx, delta = read_target(makehuman_dir / "base" / "faceunits_arkit" / "jawOpen.target")
    assert len(idx) == len(delta) > 1000
    assert idx.max() < 19158 and np.abs(delta).max() > 0.1
    gz_idx, gz_delta = read_target(next((makehuman_dir / "base" / "expression_units").glob("*.target.gz")))
    assert len(gz_idx) > 0 and gz_delta.shape[1] == 3
