"""Registration from a user's rough placement, without ST points: the contact fit, the LD pull, the fit report."""

import subprocess
import sys

import numpy as np
import pytest

from emotional_avatar.accessories import register_accessory
from emotional_avatar.accessories.contact_fit import open_boundary_triangles, rough_triangles
from emotional_avatar.accessories.registration import contact_profile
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


def test_brows_tilted_by_an_unlucky_start_are_fitted_again(makehuman_dir, heads):
    """A rough placement (the fifth of seed 101) from which one contact fit settles tilted across the brow
    ridge: the fit from seven starts keeps the one that touches best, on the brows' own placement."""
    from emotional_avatar.accessories import Surface
    from emotional_avatar.accessories.contact_fit import fit_on_skin
    from emotional_avatar.accessories.registration import THIN_PROFILE
    from emotional_avatar.deform import mesh_triangles

    face, positions = heads["default"]
    b = bench()
    asset = read_asset(makehuman_dir / "accessories" / "eyebrow001" / "eyebrow001.mhclo")
    truth = asset.fit.apply(positions)
    height = np.ptp(face.vertices[:, 1])
    rng = np.random.default_rng(101)
    start = [b.perturbation(rng, truth.mean(axis=0), height).apply(truth) for _ in range(5)][-1]
    profile = {k: v for k, v in THIN_PROFILE.items() if k != "restarts"}
    single = fit_on_skin(Surface(face.vertices, mesh_triangles(face)), start, height, **profile)
    assert np.linalg.norm(single.similarity.apply(start) - truth, axis=1).mean() > 0.01 * height
    accessory = PolyMesh(start, asset.mesh.loop_starts, asset.mesh.loop_totals, asset.mesh.corner_verts)
    reg = register_accessory(face, accessory, name="eyebrow001")
    assert np.linalg.norm(reg.vertices - truth, axis=1).mean() < 0.005 * height


@pytest.fixture(scope="module")
def short_hair_runs(makehuman_dir, heads):
    return _runs(makehuman_dir, *heads["default"], "short02", 3, seed=5)


def test_short_hair_registers_within_the_issue_bounds(short_hair_runs):
    """short02 from three rough placements (the full bench: ten, see bench/NOTES.md): mean 0.5 %, worst 2 %."""
    assert np.mean([r[1] for r in short_hair_runs]) < 0.005
    assert np.mean([r[2] for r in short_hair_runs]) < 0.02
    for start, mean, worst, reg in short_hair_runs:
        assert mean < 0.2 * start and reg.report["converged"]


def test_the_fit_does_not_depend_on_the_start(short_hair_runs):
    """Every rough placement ends at the same fit: what error is left is where the objective has its minimum."""
    first = short_hair_runs[0][3].vertices
    height = short_hair_runs[0][3].report["head_height"]
    for *_, reg in short_hair_runs[1:]:
        assert np.linalg.norm(reg.vertices - first, axis=1).max() < 1e-3 * height


@pytest.mark.xfail(strict=True, reason="ponytail01's cap stands 0.25-0.8 % of the head's height off the skin "
                   "where it comes closest: a contact fit shrinks and tilts it (bench/NOTES.md, issue 15)")
def test_the_ponytail_registers_within_the_issue_bounds(makehuman_dir, heads):
    runs = _runs(makehuman_dir, *heads["default"], "ponytail01", 2, seed=5)
    assert np.mean([r[1] for r in runs]) < 0.005
    assert np.mean([r[2] for r in runs]) < 0.02


def test_hair_rests_on_the_smooth_skin_only():
    """A sphere with a sharp ridge: the ridge's triangles are rough, the sphere's away from it are not; hair
    (by its name, or reaching the crown) fits on smooth skin only, brows and glasses on all of it."""
    lat, lon = np.meshgrid(np.linspace(0.05, np.pi - 0.05, 40), np.linspace(0, 2 * np.pi, 80, endpoint=False),
                           indexing="ij")
    radius = 1.0 + 0.15 * np.exp(-((lon - np.pi) / 0.05) ** 2)          # a thin ridge along one meridian
    V = np.stack([np.sin(lat) * np.cos(lon), np.cos(lat), np.sin(lat) * np.sin(lon)], -1) * radius[..., None]
    i, j = np.meshgrid(np.arange(39), np.arange(80), indexing="ij")
    a, b, c, d = i * 80 + j, i * 80 + (j + 1) % 80, (i + 1) * 80 + (j + 1) % 80, (i + 1) * 80 + j
    F = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    rough = rough_triangles(V.reshape(-1, 3), F, 0.15)              # about two rows of the grid
    lon_of, lat_of = lon.ravel()[F].mean(axis=1), lat.ravel()[F].mean(axis=1)
    band = np.abs(lat_of - np.pi / 2) < 1.0                            # away from the poles' crowded rows
    assert rough[band & (np.abs(lon_of - np.pi) < 0.05)].all()
    assert not rough[band & (np.abs(lon_of - np.pi) > 0.5)].any()
    assert contact_profile("hair") == contact_profile("short02", covers_crown=True) == {"smooth_skin_only": True}
    assert contact_profile("short02") == contact_profile("glasses", covers_crown=True) == {}
    assert "smooth_skin_only" not in contact_profile("eyebrow001", covers_crown=True)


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
