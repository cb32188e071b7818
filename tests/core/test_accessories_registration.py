"""Registration against MakeHuman's mhclo fits, and following the face with real face units."""

import numpy as np
import pytest

from emotional_avatar.accessories import AccessoryFollower, Surface, register_accessory
from emotional_avatar.accessories.evaluation import clearance_change, point_errors
from emotional_avatar.deform import DeformationBasis, mesh_triangles
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import PolyMesh

from accessory_setup import displaced_accessory
from makehuman_head import face_unit


@pytest.fixture(scope="module", params=["eyebrow001", "short02"])
def case(request, makehuman_dir):
    return request.param, displaced_accessory(makehuman_dir, request.param, seed=1)


@pytest.fixture(scope="module")
def registered(case):
    name, (head, base, base_index, fit, truth, accessory, st) = case
    return {rule: register_accessory(head, accessory, st=st, rule=rule) for rule in ("vertex", "triangle")}


def test_registration_recovers_the_mhclo_fit(case, registered):
    name, (head, base, base_index, fit, truth, accessory, st) = case
    start = point_errors(accessory.vertices, truth)
    size = np.linalg.norm(np.ptp(head.vertices, axis=0))
    tri = point_errors(registered["triangle"].vertices, truth)
    vert = point_errors(registered["vertex"].vertices, truth)
    assert tri["mean"] < 0.4 * start["mean"] and tri["mean"] < 0.008 * size     # < 0.8 % of the head
    assert tri["max"] < 0.015 * size
    assert tri["mean"] < vert["mean"]        # barycentric binding beats the nearest-vertex rule
    assert registered["triangle"].report["ld_points"] >= min(100, accessory.n_vertices)


def test_refinement_without_st_pulls_a_lifted_eyebrow_back(makehuman_dir):
    head, base, base_index, fit, truth, accessory, _ = displaced_accessory(
        makehuman_dir, "eyebrow001", angle_deg=0, scale=0, shift=0, noise=0)
    # lifted off the forehead along +z and tilted slightly: no ST points, the current placement only
    lifted = PolyMesh(truth + [0, 0, 0.06], accessory.loop_starts, accessory.loop_totals, accessory.corner_verts)
    plain = register_accessory(head, lifted, refine=False)
    refined = register_accessory(head, lifted, refine=True)
    assert point_errors(refined.aligned, truth)["mean"] < 0.5 * point_errors(plain.aligned, truth)["mean"]


def test_following_face_units_tracks_the_mhclo_fit(makehuman_dir, case, registered):
    name, (head, base, base_index, fit, truth, accessory, st) = case
    tris = mesh_triangles(head)
    rest = Surface(head.vertices, tris)
    for unit in ("browInnerUp", "jawOpen", "mouthSmileLeft"):
        full = face_unit(makehuman_dir, unit, base.n_vertices)
        driven = fit.apply(base.vertices + full) - truth
        deformed = Surface(head.vertices + full[base_index], tris)
        errors = {}
        for rule, reg in registered.items():
            u = AccessoryFollower.from_registration(reg).follow(full[base_index])
            errors[rule] = point_errors(u, driven)
            clear = clearance_change(rest, reg.vertices, deformed, reg.vertices + u, near=0.1)
            assert clear["penetration"] < 0.003 and clear["gap"] < 0.003      # 0.3 mm
        motion = np.linalg.norm(driven, axis=1).max()
        # the accessory moves with the face: residual well below the face unit's own motion
        assert errors["triangle"]["max"] < 0.25 * motion + 1e-4
        assert errors["triangle"]["mean"] <= errors["vertex"]["mean"] + 1e-6


def test_composed_map_gives_exact_shape_keys(makehuman_dir, case, registered):
    name, (head, base, base_index, fit, truth, accessory, st) = case
    follower = AccessoryFollower.from_registration(registered["triangle"])
    rng = np.random.default_rng(3)
    handles = rng.choice(head.n_vertices, 40, replace=False)
    face_basis = DeformationBasis().fit(head, handles)
    composed = follower.composed(face_basis)
    u_h = rng.normal(scale=0.02, size=(40, 3)).astype(np.float32)
    direct = follower.follow(face_basis.apply(u_h).astype(np.float64))
    np.testing.assert_allclose(composed @ u_h, direct, atol=1e-6)
    # shape keys add: key(a k1 + b k2) = a key(k1) + b key(k2)
    k1, k2 = (face_unit(makehuman_dir, n, base.n_vertices)[base_index] for n in ("jawOpen", "browInnerUp"))
    np.testing.assert_allclose(follower.shape_key(0.3 * k1 + 0.7 * k2),
                               0.3 * follower.shape_key(k1) + 0.7 * follower.shape_key(k2), atol=1e-6)


def test_follow_rejects_wrong_face(case, registered):
    follower = AccessoryFollower.from_registration(registered["triangle"])
    with pytest.raises(InvalidInputError):
        follower.follow(np.zeros((10, 3)))


def test_follower_rebuilt_from_saved_binding(makehuman_dir, case, registered, tmp_path):
    name, (head, base, base_index, fit, truth, accessory, st) = case
    reg = registered["triangle"]
    reg.binding.save(tmp_path / "b.npz")
    fitted = PolyMesh(reg.vertices, accessory.loop_starts, accessory.loop_totals, accessory.corner_verts)
    rebuilt = AccessoryFollower.from_binding(type(reg.binding).load(tmp_path / "b.npz"), fitted)
    u_face = face_unit(makehuman_dir, "jawOpen", base.n_vertices)[base_index]
    original = AccessoryFollower.from_registration(reg).follow(u_face)
    np.testing.assert_allclose(rebuilt.follow(u_face), original, atol=1e-6)
    with pytest.raises(InvalidInputError):
        AccessoryFollower.from_binding(reg.binding, head)          # not the accessory
