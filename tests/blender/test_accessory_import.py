"""Accessories in Blender: Import MakeHuman Asset, Register Selected from a rough placement, rigid props, the panel."""

import json

import bpy
import numpy as np
import pytest
from mathutils import Matrix

from panelkit import draw
from testdata import shared

ACCESSORIES = ("meshes", "makehuman", "accessories")


def _default_head():
    assert bpy.ops.avatar.add_default_avatar('EXEC_DEFAULT') == {'FINISHED'}
    return bpy.context.active_object


def _local(obj):
    return np.array([v.co for v in obj.data.vertices], dtype=np.float64)


def _truth(name, head):
    """Where the asset's .mhclo puts it on the default head (the head's local frame)."""
    from emotional_avatar.accessories.makehuman import base_positions, read_asset
    from emotional_avatar.avatar.default import load_default_avatar
    from emotional_avatar.mesh import read_obj

    avatar = load_default_avatar()
    base = read_obj(shared("meshes", "makehuman", "base", "base.obj")).vertices
    asset = read_asset(shared(*ACCESSORIES, name, f"{name}.mhclo"))
    return asset, asset.fit.apply(base_positions(_local(head), avatar.base_index, base))


def _select(accessory, face):
    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    accessory.select_set(True)
    face.select_set(True)
    bpy.context.view_layer.objects.active = face


def _placed_object(name, vertices, asset, head):
    from emotional_avatar_extension.operators.adapters.meshes import mesh_from_polymesh
    from emotional_avatar.mesh import PolyMesh

    mesh = PolyMesh(vertices, asset.mesh.loop_starts, asset.mesh.loop_totals, asset.mesh.corner_verts)
    obj = bpy.data.objects.new(name, mesh_from_polymesh(name, mesh))
    obj.matrix_world = head.matrix_world.copy()
    bpy.context.collection.objects.link(obj)
    return obj


def test_import_places_a_makehuman_asset_exactly_on_the_default_avatar(ext, empty_scene):
    head = _default_head()
    path = str(shared(*ACCESSORIES, "short02", "short02.mhclo"))
    assert bpy.ops.avatar.import_makehuman_asset('EXEC_DEFAULT', filepath=path) == {'FINISHED'}
    hair = next(o for o in head.children if "short02" in o.name)
    asset, truth = _truth("short02", head)
    height = np.ptp(_local(head)[:, 1])
    assert np.linalg.norm(_local(hair) - truth, axis=1).max() < 0.0005 * height
    assert json.loads(hair["emotional_avatar_fit"])["placement"] == "mhclo"
    assert json.loads(hair["emotional_avatar_binding"])["motion"] == "deform"
    assert hair.data.shape_keys is not None and "jawOpen" in hair.data.shape_keys.key_blocks
    from emotional_avatar_extension.panels.avatar import VIEW3D_PT_emotional_avatar_accessories

    labels = draw(VIEW3D_PT_emotional_avatar_accessories).labels()
    assert "placed by .mhclo" in labels and "Gap mean" in labels


def test_import_refuses_a_missing_file_and_leaves_the_scene(ext, empty_scene):
    head = _default_head()
    before = len(bpy.data.objects)
    bound = {c.name for c in head.children if "emotional_avatar_binding" in c}      # the teeth and tongue
    with pytest.raises(RuntimeError, match="no .mhclo file"):              # bpy.ops raises on an ERROR report
        bpy.ops.avatar.import_makehuman_asset('EXEC_DEFAULT', filepath="/nonexistent/x.mhclo")
    assert len(bpy.data.objects) == before
    assert {c.name for c in head.children if "emotional_avatar_binding" in c} == bound


def test_register_selected_brings_rough_eyebrows_onto_their_place(ext, empty_scene):
    """The issue's measure on three perturbations (seeds 7-9): mean under 0.5% of the head height on
    average, worst under 2% in each (bench/accessory_registration.py runs ten)."""
    import importlib.util

    from testdata import ROOT

    spec = importlib.util.spec_from_file_location("bench_acc", ROOT / "bench" / "accessory_registration.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    head = _default_head()
    asset, truth = _truth("eyebrow001", head)
    height = np.ptp(_local(head)[:, 1])
    means = []
    for seed in (7, 8, 9):
        start = bench.perturbation(np.random.default_rng(seed), truth.mean(axis=0), height).apply(truth)
        brows = _placed_object("Eyebrows", start, asset, head)
        _select(brows, head)
        assert bpy.ops.avatar.register_accessory('EXEC_DEFAULT') == {'FINISHED'}
        assert brows.parent is head
        error = np.linalg.norm(_local(brows) - truth, axis=1) / height
        assert error.max() < 0.02, (seed, error.max())
        means.append(error.mean())
        report = json.loads(brows["emotional_avatar_fit"])
        assert report["converged"] is True and report["gap_worst"] >= report["gap_mean"]
    assert np.mean(means) < 0.005, means


def test_a_fit_that_does_not_converge_changes_nothing(ext, empty_scene):
    head = _default_head()
    asset, truth = _truth("eyebrow001", head)
    far = _placed_object("Eyebrows", truth + [0.0, 0.0, 1.5], asset, head)
    _select(far, head)
    before = _local(far)
    with pytest.raises(RuntimeError, match="did not converge"):
        bpy.ops.avatar.register_accessory('EXEC_DEFAULT')
    np.testing.assert_array_equal(_local(far), before)
    assert "emotional_avatar_binding" not in far and far.parent is None


def test_glasses_bind_rigidly_and_the_kind_can_be_switched(ext, empty_scene):
    import importlib.util

    from emotional_avatar.avatar.default import load_default_avatar
    from emotional_avatar_extension.operators.adapters.meshes import mesh_from_polymesh
    from testdata import ROOT

    spec = importlib.util.spec_from_file_location("bench_acc", ROOT / "bench" / "accessory_registration.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    head = _default_head()
    from emotional_avatar_extension.operators.adapters.meshes import polymesh_from_mesh

    glasses = bench.glasses(polymesh_from_mesh(head.data), load_default_avatar().eye_centres)
    obj = bpy.data.objects.new("Glasses", mesh_from_polymesh("Glasses", glasses))
    obj.matrix_world = Matrix.Translation((0.0, 0.0, 0.002)) @ head.matrix_world     # 2 mm high: it settles
    bpy.context.collection.objects.link(obj)
    _select(obj, head)
    assert bpy.ops.avatar.register_accessory('EXEC_DEFAULT', motion='auto') == {'FINISHED'}
    assert json.loads(obj["emotional_avatar_binding"])["motion"] == "rigid"
    shape = _local(obj)
    from scipy.spatial.distance import pdist

    # every face unit's key of the glasses is a rigid pose of them
    rest = pdist(shape)
    for key in obj.data.shape_keys.key_blocks[1:]:
        posed = np.array([p.co for p in key.points], dtype=np.float64)
        assert np.abs(pdist(posed) - rest).max() < 1e-5          # float32 keys in Blender
    assert bpy.ops.avatar.set_accessory_motion('EXEC_DEFAULT', accessory=obj.name, motion='deform') == {'FINISHED'}
    assert json.loads(obj["emotional_avatar_binding"])["motion"] == "deform"
    np.testing.assert_allclose(_local(obj), shape, atol=1e-6)       # rebinding does not move it
