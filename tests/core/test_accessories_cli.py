"""The ``register`` command on real files: fit error reported, bad input as one-line errors (exit 2)."""

import numpy as np
import pytest

from emotional_avatar.accessories import Binding
from emotional_avatar.cli import main
from emotional_avatar.mesh import PolyMesh, read_obj, write_obj

from accessory_setup import displaced_accessory


@pytest.fixture(scope="module")
def files(makehuman_dir, tmp_path_factory):
    head, base, base_index, fit, truth, accessory, st = displaced_accessory(makehuman_dir, "eyebrow001", seed=2)
    d = tmp_path_factory.mktemp("register")
    write_obj(d / "face.obj", head)
    write_obj(d / "brow.obj", accessory)
    write_obj(d / "truth.obj", accessory, truth)
    return d, head, truth


def test_register_writes_fit_and_binding(files, capsys):
    d, head, truth = files
    code = main(["register", "--face", str(d / "face.obj"), "--accessory", str(d / "brow.obj"),
                 "--out", str(d / "fitted.obj"), "--binding", str(d / "b.json"), "--reference", str(d / "truth.obj")])
    out = capsys.readouterr().out
    assert code == 0 and "fit error vs reference" in out
    fitted = read_obj(d / "fitted.obj")
    start = np.linalg.norm(read_obj(d / "brow.obj").vertices - truth, axis=1).mean()
    # without ST points only the distance to the skin is pinned: the brow must come closer, not exactly home
    assert np.linalg.norm(fitted.vertices - truth, axis=1).mean() < start
    binding = Binding.load(d / "b.json")
    binding.check_face(read_obj(d / "face.obj"))


def test_bad_input_is_one_line_exit_2(files, capsys, tmp_path):
    d, head, truth = files
    (tmp_path / "broken.obj").write_text("v 0 0 0\nf 1 2 3\n")
    cases = [["--face", str(tmp_path / "missing.obj"), "--accessory", str(d / "brow.obj")],
             ["--face", str(d / "face.obj"), "--accessory", str(tmp_path / "broken.obj")],
             ["--face", str(d / "face.obj"), "--accessory", str(d / "brow.obj"), "--st-group", "a"],
             ["--face", str(d / "face.obj"), "--accessory", str(d / "brow.obj"), "--st-group", "a",
              "--st-group", "b", "--st-group", "c"],
             ["--face", str(d / "face.obj"), "--accessory", str(d / "brow.obj"), "--ld-group", "nope"]]
    for args in cases:
        assert main(["register", *args, "--out", str(tmp_path / "o.obj")]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error: ") and "\n" not in err


def test_st_groups_from_obj_groups(files, tmp_path, capsys):
    d, head, truth = files
    brow = read_obj(d / "brow.obj")
    face = read_obj(d / "face.obj")
    # three ST groups, one polygon each: accessory polygons and the face polygons under their true places
    from emotional_avatar.accessories import Surface
    _, poly_of_tri = face.triangulate()
    surface = Surface(face.vertices, face.triangulate()[0])
    picks = [0, 40, 90]
    acc_groups, face_groups = {}, {}
    for i, p in enumerate(picks):
        acc_groups[f"st{i}"] = np.array([p])
        corners = brow.corner_verts[brow.loop_starts[p]:brow.loop_starts[p] + brow.loop_totals[p]]
        hit = surface.closest(truth[corners].mean(axis=0, keepdims=True))
        face_groups[f"st{i}"] = poly_of_tri[hit.triangle]
    brow_g = PolyMesh(brow.vertices, brow.loop_starts, brow.loop_totals, brow.corner_verts, groups=acc_groups)
    face_g = PolyMesh(face.vertices, face.loop_starts, face.loop_totals, face.corner_verts, groups=face_groups)
    _write_groups(tmp_path / "brow_g.obj", brow_g)
    _write_groups(tmp_path / "face_g.obj", face_g)
    args = ["register", "--face", str(tmp_path / "face_g.obj"), "--accessory", str(tmp_path / "brow_g.obj"),
            "--out", str(tmp_path / "fit.obj"), "--st-group", "st0", "--st-group", "st1", "--st-group", "st2",
            "--rule", "vertex"]
    assert main(args) == 0
    fitted = read_obj(tmp_path / "fit.obj").vertices
    assert np.linalg.norm(fitted - truth, axis=1).mean() < 0.5 * np.linalg.norm(brow.vertices - truth, axis=1).mean()


def _write_groups(path, mesh):
    """OBJ with each group's polygons under a ``g`` line (write_obj writes no groups)."""
    lines = [f"v {x} {y} {z}" for x, y, z in mesh.vertices]
    polys = mesh.polygons()
    grouped = set()
    for name, members in mesh.groups.items():
        lines.append(f"g {name}")
        for p in members:
            lines.append("f " + " ".join(str(v + 1) for v in polys[p]))
            grouped.add(int(p))
    lines.append("g rest")
    lines += ["f " + " ".join(str(v + 1) for v in poly) for i, poly in enumerate(polys) if i not in grouped]
    path.write_text("\n".join(lines) + "\n")


def test_default_accessory_from_the_cli(files, tmp_path, capsys):
    d, head, truth = files
    out = tmp_path / "beard.obj"
    assert main(["register", "--face", str(d / "face.obj"), "--default", "beard", "--out", str(out),
                 "--binding", str(tmp_path / "beard.npz")]) == 0
    beard = read_obj(out)
    assert beard.n_vertices > 1000
    Binding.load(tmp_path / "beard.npz").check_face(read_obj(d / "face.obj"))
    assert "LD points" in capsys.readouterr().out
