"""Registration from a user's rough placement, without ST points: the contact fit, the LD pull, the fit report."""

import subprocess
import sys

import numpy as np
import pytest

from emotional_avatar.accessories import register_accessory
from emotional_avatar.accessories.contact_fit import open_boundary_triangles
from emotional_avatar.accessories.makehuman import read_asset
from emotional_avatar.mesh import PolyMesh, write_obj

from accessory_bench import bench
from testdata import ROOT


@pytest.fixture(scope="module")
def heads():
    return bench().heads()


def _runs(makehuman_dir, face, positions, name, runs, seed=0):
    b = bench()
    asset = read_asset(makehuman_dir / "accessories" / name / f"{name}.mhclo")
    truth = asset.fit.apply(positions)
    height = np.ptp(face.vertices[:, 1])
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(runs):
        start = b.perturbation(rng, truth.mean(axis=0), height).apply(truth)
        accessory = PolyMesh(start, asset.mesh.loop_starts, asset.mesh.loop_totals, asset.mesh.corner_verts)
        reg = register_accessory(face, accessory, name=name)
        err = np.linalg.norm(reg.vertices - truth, axis=1) / height
        out.append((np.linalg.norm(start - truth, axis=1).mean() / height, err.mean(), err.max(), reg))
    return out


@pytest.mark.parametrize("head", ["default", "foreign"])
def test_eyebrows_register_to_their_mhclo_placement(makehuman_dir, heads, head):
    """The issue's bound: mean 0.5 %, worst 2 % of the head's height, averaged over ten rough placements."""
    runs = _runs(makehuman_dir, *heads[head], "eyebrow001", 10)
    assert np.mean([r[1] for r in runs]) < 0.005
    assert np.mean([r[2] for r in runs]) < 0.02
    assert all(r[3].report["converged"] for r in runs)


def test_hair_gets_closer_and_its_scale_is_corrected(makehuman_dir, heads):
    """short02 from three rough placements (3 % scale errors): the fit removes most of the error."""
    runs = _runs(makehuman_dir, *heads["default"], "short02", 3, seed=5)
    for start, mean, worst, reg in runs:
        assert mean < 0.4 * start and worst < 0.02
        assert reg.report["converged"]


def test_the_contact_layer_is_pulled_out_of_the_skin(makehuman_dir, heads):
    face, positions = heads["default"]
    start, mean, worst, reg = _runs(makehuman_dir, face, positions, "eyebrow001", 1, seed=2)[0]
    assert reg.report["ld_pull_max"] > 0                       # the LD deformation did something
    assert reg.report["penetration"] < 0.001 * reg.report["head_height"]
    assert reg.report["gap_mean"] <= reg.report["gap_worst"] < 0.02 * reg.report["head_height"]


def test_a_placement_far_from_the_face_is_reported_not_applied(makehuman_dir, heads, tmp_path):
    face, positions = heads["default"]
    asset = read_asset(makehuman_dir / "accessories" / "eyebrow001" / "eyebrow001.mhclo")
    far = asset.fit.apply(positions) + [0.0, 0.0, 1.5]         # half a head in front of the face
    accessory = PolyMesh(far, asset.mesh.loop_starts, asset.mesh.loop_totals, asset.mesh.corner_verts)
    assert register_accessory(face, accessory, name="eyebrows").report["converged"] is False
    write_obj(tmp_path / "face.obj", face)
    write_obj(tmp_path / "far.obj", accessory)
    cmd = [sys.executable, "-m", "emotional_avatar", "register", "--face", str(tmp_path / "face.obj"),
           "--accessory", str(tmp_path / "far.obj"), "--out", str(tmp_path / "out.obj")]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 2 and "did not converge" in done.stderr
    assert not (tmp_path / "out.obj").exists()


def test_register_cli_prints_the_fit_report(makehuman_dir, heads, tmp_path):
    face, positions = heads["default"]
    runs = _runs(makehuman_dir, face, positions, "eyebrow001", 1, seed=4)
    start = runs[0][3].aligned                                    # any nearby placement
    asset = read_asset(makehuman_dir / "accessories" / "eyebrow001" / "eyebrow001.mhclo")
    write_obj(tmp_path / "face.obj", face)
    write_obj(tmp_path / "brows.obj", asset.mesh, start + [0.0, 0.02, 0.01])
    cmd = [sys.executable, "-m", "emotional_avatar", "register", "--face", str(tmp_path / "face.obj"),
           "--accessory", str(tmp_path / "brows.obj"), "--out", str(tmp_path / "out.obj"), "--name", "eyebrows",
           "--binding", str(tmp_path / "b.json")]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "contact-layer gap mean" in done.stdout and "fit converged" in done.stdout


def test_open_boundary_triangles_are_the_cut():
    # two triangles sharing an edge: every triangle has an open edge; a closed tetrahedron has none
    assert open_boundary_triangles(np.array([[0, 1, 2], [2, 1, 3]])).all()
    tet = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]])
    assert not open_boundary_triangles(tet).any()
