"""mhclo reading and MakeHuman's fitting rule on the real accessories."""

import numpy as np
import pytest

from emotional_avatar.accessories import read_mhclo
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import read_obj

NAMES = ["eyebrow001", "eyelashes01", "short02", "ponytail01"]


@pytest.mark.parametrize("name", NAMES)
def test_reads_every_accessory(makehuman_dir, base_mesh, name):
    fit = read_mhclo(makehuman_dir / "accessories" / name / f"{name}.mhclo")
    mesh = read_obj(makehuman_dir / "accessories" / name / f"{name}.obj")
    assert fit.n_vertices == mesh.n_vertices
    assert fit.refs.max() < base_mesh.n_vertices
    np.testing.assert_allclose(fit.weights.sum(axis=1), 1.0, atol=2e-5)
    assert set(fit.scales) == {0, 1, 2}
    points = fit.apply(base_mesh.vertices)
    assert points.shape == (mesh.n_vertices, 3) and np.all(np.isfinite(points))


def test_offsets_scale_per_axis_with_the_body(makehuman_dir, base_mesh):
    """MakeHuman scales offset component a by |base[v1, a] - base[v2, a]| / length: stretching the
    base mesh along x stretches the fitted proxy along x exactly (weights sum to 1)."""
    fit = read_mhclo(makehuman_dir / "accessories" / "short02" / "short02.mhclo")
    stretch = np.array([1.7, 1.0, 0.6])
    a = fit.apply(base_mesh.vertices * stretch)
    b = fit.apply(base_mesh.vertices) * stretch
    assert np.abs(a - b).max() < 1e-3      # weights sum to 1 +- 1e-5 in the file
    # and the offsets matter: without their scaling the two would differ by far more
    plain = np.einsum("kj,kjd->kd", fit.weights, (base_mesh.vertices * stretch)[fit.refs]) + fit.offsets
    assert np.abs(plain - b).max() > 0.05


def test_single_index_lines_and_material_inside_verts(tmp_path):
    path = tmp_path / "x.mhclo"
    path.write_text("name x\nx_scale 0 1 2.0\nverts 0\nmaterial x.mhmat\n3\n0 1 2 0.5 0.25 0.25 0.1 0 0\n")
    fit = read_mhclo(path)
    V = np.array([[0.0, 0, 0], [4, 0, 0], [0, 4, 0], [1, 1, 1]])
    np.testing.assert_allclose(fit.apply(V), [[1, 1, 1], [1 + 0.1 * 4 / 2.0, 1, 0]])


@pytest.mark.parametrize("text", ["verts 0\n0 1 2 0.5\n", "name y\n", "verts 0\n0 1 2 a b c 0 0 0\n"])
def test_malformed_files_raise(tmp_path, text):
    path = tmp_path / "bad.mhclo"
    path.write_text(text)
    with pytest.raises(InvalidInputError):
        read_mhclo(path)


def test_fit_to_too_small_base_raises(makehuman_dir):
    fit = read_mhclo(makehuman_dir / "accessories" / "eyebrow001" / "eyebrow001.mhclo")
    with pytest.raises(InvalidInputError):
        fit.apply(np.zeros((100, 3)))
