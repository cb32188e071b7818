"""Rigid props: a code-built pair of glasses keeps its shape through every face unit and EA expression key,
with its nose pads on the nose; the binding kind's default and its persistence."""

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from emotional_avatar.accessories import Surface, register_accessory
from emotional_avatar.accessories.binding import Binding
from emotional_avatar.accessories.rigid import RigidFollower, default_motion
from emotional_avatar.avatar.default import load_default_avatar
from emotional_avatar.deform import fixed_by_distance, mesh_triangles
from emotional_avatar.errors import InvalidInputError

from accessory_bench import bench


def _ea_keys(avatar):
    """The default avatar's EA expression keys (B · P_k), made as set-up makes them, with its known handles."""
    from emotional_avatar.animation.defaults import expression_library
    from emotional_avatar.animation.patterns import avatar_patterns, shape_key_offsets
    from emotional_avatar.animation.rig import AvatarRig
    from emotional_avatar.templates.avatar import default_handle_vertices

    head = avatar.head
    handles = default_handle_vertices(head.n_vertices)
    fixed = fixed_by_distance(head.vertices, mesh_triangles(head), handles, 0.9 * np.ptp(head.vertices[handles, 1]))
    rig = AvatarRig.create(head, handles, np.setdiff1d(fixed, handles))
    offsets = shape_key_offsets(rig.fit_basis(head), avatar_patterns(expression_library(), rig.handle_positions(head)))
    return {name: np.asarray(u, dtype=np.float64) for name, u in offsets.items()}


@pytest.fixture(scope="module")
def default_case():
    avatar = load_default_avatar()
    keys = {name: avatar.face_unit_dense(name) for name in avatar.face_units}
    keys.update(_ea_keys(avatar))
    return avatar.head, avatar.eye_centres, keys


@pytest.fixture(scope="module")
def foreign_case(default_case):
    """The foreign head (reshaped, cm, split triangles) with the default keys carried through its warp."""
    b = bench()
    head, eyes, keys = default_case
    face = b.heads()["foreign"][0]
    F = mesh_triangles(head)
    edges = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)

    def carried(u):
        moved = b.warp(head.vertices + u) - b.warp(head.vertices)
        return np.concatenate([moved, 0.5 * (moved[edges[:, 0]] + moved[edges[:, 1]])])
    some = dict(list(keys.items())[::4])                       # every fourth key: a fair sample, a quarter the time
    return face, b.warp(eyes), {name: carried(u) for name, u in some.items()}


@pytest.mark.parametrize("which", ["default_case", "foreign_case"])
def test_glasses_stay_rigid_with_pads_on_the_nose(request, which):
    face, eyes, keys = request.getfixturevalue(which)
    glasses = bench().glasses(face, eyes)
    reg = register_accessory(face, glasses, refine=False, motion="rigid", name="glasses")
    follower = reg.follower()
    assert isinstance(follower, RigidFollower) and reg.binding.motion == "rigid"
    np.testing.assert_array_equal(reg.vertices, glasses.vertices)          # placed, never deformed
    height = np.ptp(face.vertices[:, 1])
    contacts = reg.binding.accessory_vertices
    assert 3 <= len(contacts) < 0.2 * glasses.n_vertices
    rest = pdist(reg.vertices)
    tris = mesh_triangles(face)
    worst_shape = worst_pad = 0.0
    for name, u in keys.items():
        posed = reg.vertices + follower.shape_key(u).astype(np.float64)
        worst_shape = max(worst_shape, np.abs(pdist(posed) - rest).max())
        skin = Surface(face.vertices + u, tris)
        worst_pad = max(worst_pad, np.abs(skin.closest(posed[contacts]).signed_distance).max())
    assert worst_shape < 1e-6 * height                   # the 1e-6: no bending at all
    assert worst_pad < 0.003 * height                     # pads and tips stay on the skin (0.3 % of the head)
    moved = max(np.abs(follower.shape_key(u)).max() for u in keys.values())
    assert moved > 0.001 * height                         # and the glasses did move with the face


def test_rigid_binding_round_trips_and_refuses_a_bad_motion(default_case, tmp_path):
    face, eyes, _ = default_case
    reg = register_accessory(face, bench().glasses(face, eyes), refine=False, motion="rigid", name="glasses")
    reg.binding.save(tmp_path / "b.json")
    assert Binding.load(tmp_path / "b.json").motion == "rigid"
    doc = reg.binding.to_dict()
    doc["motion"] = "wobbly"
    with pytest.raises(InvalidInputError, match="motion"):
        Binding.from_dict(doc)
    with pytest.raises(InvalidInputError, match="motion"):
        register_accessory(face, bench().glasses(face, eyes), refine=False, motion="wobbly")


def test_default_motion_by_name_then_by_shape(default_case):
    assert default_motion("Round Glasses", 0.5) == "rigid"
    assert default_motion("short02 hair", 0.01) == "deform"
    assert default_motion("eyebrow001", 0.0) == "deform"
    assert default_motion("thing", 0.01) == "rigid" and default_motion("thing", 0.4) == "deform"
    face, eyes, _ = default_case
    auto = register_accessory(face, bench().glasses(face, eyes), refine=False, motion="auto", name="prop")
    assert auto.binding.motion == "rigid"                 # a few pads and tips touch: a prop


def test_the_per_frame_path_poses_the_glasses_rigidly(default_case):
    """Live mode: face handles -> contact points (S · B_face) -> one rigid fit per frame."""
    from emotional_avatar.deform import DeformationBasis
    from emotional_avatar.templates.avatar import default_handle_vertices

    face, eyes, keys = default_case
    reg = register_accessory(face, bench().glasses(face, eyes), refine=False, motion="rigid", name="glasses")
    follower = reg.follower()
    handles = default_handle_vertices(face.n_vertices)
    basis = DeformationBasis().fit(face, handles)
    contact_map = follower.contact_map(basis)
    assert contact_map.shape == (len(reg.binding.accessory_vertices), len(handles))
    u_h = np.random.default_rng(0).normal(scale=0.01, size=(len(handles), 3)).astype(np.float32)
    live = reg.vertices + follower.pose(contact_map @ u_h)
    np.testing.assert_allclose(live, reg.vertices + follower.follow(basis.apply(u_h).astype(np.float64)), atol=1e-5)
    assert np.abs(pdist(live) - pdist(reg.vertices)).max() < 1e-5          # float32 on this path
