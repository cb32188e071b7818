"""MakeHuman assets: reading .obj + .mhclo + .mhmat, exact placement on MakeHuman topology, registration elsewhere."""

import numpy as np
import pytest

from emotional_avatar.accessories.makehuman import (asset_files, fit_asset, makehuman_index, read_asset,
                                                    read_mhmat)
from emotional_avatar.assets.paths import data_dir
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import PolyMesh

from accessory_bench import bench

ASSETS = ("eyebrow001", "eyelashes01", "short02", "ponytail01")


@pytest.fixture(scope="module")
def heads():
    return bench().heads()


def _asset(makehuman_dir, name):
    return read_asset(makehuman_dir / "accessories" / name / f"{name}.mhclo")


def test_reads_the_three_files_and_names_the_kind(makehuman_dir):
    folder = makehuman_dir / "accessories" / "eyebrow001"
    obj, mhclo, mhmat = asset_files(folder / "eyebrow001.obj")
    assert (obj.name, mhclo.name, mhmat.name) == ("eyebrow001.obj", "eyebrow001.mhclo", "eyebrow001.mhmat")
    asset = _asset(makehuman_dir, "eyebrow001")
    assert asset.kind == "eyebrows" and asset.mesh.n_vertices == asset.fit.n_vertices == 124
    assert _asset(makehuman_dir, "eyelashes01").kind == "eyelashes"
    assert _asset(makehuman_dir, "short02").kind == "hair"
    assert "diffuseTexture" in read_mhmat(mhmat)
    assert all(0.0 <= c <= 1.0 for c in asset.colour())


def test_missing_or_mismatched_files_are_refused(makehuman_dir, tmp_path):
    with pytest.raises(InvalidInputError, match="no .mhclo"):
        asset_files(tmp_path / "nothing.obj")
    source = makehuman_dir / "accessories" / "eyebrow001"
    (tmp_path / "brow.mhclo").write_text((source / "eyebrow001.mhclo").read_text())
    (tmp_path / "brow.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(InvalidInputError, match="fits 124 vertices"):
        read_asset(tmp_path / "brow.mhclo")


def test_the_default_head_is_recognised_and_a_remeshed_one_is_not(makehuman_dir, heads):
    base = makehuman_dir / "base" / "base.obj"
    default, foreign = heads["default"][0], heads["foreign"][0]
    index = makehuman_index(default, base, data_dir() / "avatar" / "default_head.npz")
    assert index is not None and len(index) == default.n_vertices
    assert makehuman_index(foreign, base, data_dir() / "avatar" / "default_head.npz") is None


@pytest.mark.parametrize("name", ASSETS)
def test_import_on_the_default_avatar_lands_on_the_mhclo_placement(makehuman_dir, heads, base_mesh, name):
    face, positions = heads["default"]
    index = makehuman_index(face, makehuman_dir / "base" / "base.obj", data_dir() / "avatar" / "default_head.npz")
    asset = _asset(makehuman_dir, name)
    reg = fit_asset(face, asset, base_mesh, index)
    height = np.ptp(face.vertices[:, 1])
    error = np.linalg.norm(reg.vertices - asset.fit.apply(positions), axis=1).max() / height
    assert reg.report["placement"] == "mhclo"
    assert error < 0.0005                                   # the bound: 0.05 % of the head's height
    assert reg.report["ld_pull_max"] < 1e-12 * height       # placed, not pulled


def test_import_on_a_moved_and_rescaled_default_head_is_still_exact(makehuman_dir, heads, base_mesh):
    """In centimetres and elsewhere: the base vertices the head lacks follow it by the similarity."""
    face, positions = heads["default"]
    moved = PolyMesh(face.vertices * 10 + [5.0, -40.0, 3.0], face.loop_starts, face.loop_totals, face.corner_verts)
    index = makehuman_index(moved, makehuman_dir / "base" / "base.obj", data_dir() / "avatar" / "default_head.npz")
    asset = _asset(makehuman_dir, "ponytail01")               # 2219 of its vertices hang from the body's back
    reg = fit_asset(moved, asset, base_mesh, index)
    # the .mhclo on the moved base mesh (its weights sum to 1 only to 1e-5, so not the moved fit itself)
    truth = asset.fit.apply(positions * 10 + [5.0, -40.0, 3.0])
    assert np.abs(reg.vertices - truth).max() < 1e-6 * np.ptp(moved.vertices[:, 1])


def test_on_a_foreign_head_the_import_falls_back_to_registration(makehuman_dir, heads, base_mesh):
    face, positions = heads["foreign"]
    asset = _asset(makehuman_dir, "eyebrow001")
    reg = fit_asset(face, asset, base_mesh, None)
    height = np.ptp(face.vertices[:, 1])
    truth = asset.fit.apply(positions)
    error = np.linalg.norm(reg.vertices - truth, axis=1) / height
    start = np.linalg.norm(bench().rough_start(asset, face, base_mesh.vertices) - truth, axis=1) / height
    assert reg.report["placement"] == "registration" and reg.report["converged"]
    assert error.mean() < 0.5 * start.mean() and error.mean() < 0.01


def test_import_cli_on_the_default_head_and_on_a_foreign_one(makehuman_dir, heads, tmp_path):
    import subprocess
    import sys

    from emotional_avatar.mesh import read_obj, write_obj
    from testdata import ROOT

    asset_path = makehuman_dir / "accessories" / "eyebrow001" / "eyebrow001.mhclo"
    base = makehuman_dir / "base" / "base.obj"
    for head in ("default", "foreign"):
        face, positions = heads[head]
        write_obj(tmp_path / f"{head}.obj", face)
        out = tmp_path / f"{head}_brows.obj"
        cmd = [sys.executable, "-m", "emotional_avatar", "import_asset", "--face", str(tmp_path / f"{head}.obj"),
               "--asset", str(asset_path), "--out", str(out), "--base", str(base),
               "--binding", str(tmp_path / f"{head}.json")]
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        truth = _asset(makehuman_dir, "eyebrow001").fit.apply(positions)
        error = np.linalg.norm(read_obj(out).vertices - truth, axis=1).mean() / np.ptp(face.vertices[:, 1])
        if head == "default":
            assert "placed exactly by its .mhclo" in done.stdout and error < 0.0005
        else:
            assert "registered (not MakeHuman topology)" in done.stdout and error < 0.01
