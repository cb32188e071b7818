"""Default accessories made from the MakeHuman head: shape, feature points, registration and following."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from emotional_avatar.accessories import AccessoryFollower, Similarity, Surface, register_accessory
from emotional_avatar.accessories.default import DEFAULT_ACCESSORIES, find_landmarks
from emotional_avatar.accessories.evaluation import clearance_change, point_errors
from emotional_avatar.deform import components, mesh_triangles
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import PolyMesh

from makehuman_head import face_unit, head_cut


@pytest.fixture(scope="module")
def head(makehuman_dir):
    return head_cut(makehuman_dir)


@pytest.fixture(scope="module")
def made(head):
    return {name: make(head[1]) for name, make in DEFAULT_ACCESSORIES.items()}


def test_landmarks_on_makehuman(head):
    marks = find_landmarks(head[1].vertices)
    # measured on base.obj: nose tip 6.91, chin underside ~6.15, mouth corners 6.65 (dm)
    assert marks.nose_tip[1] == pytest.approx(6.909)
    assert 6.05 < marks.chin_y < 6.25 and 6.55 < marks.mouth_y < 6.75


def test_made_accessories_are_sound(head, made):
    V = head[1].vertices
    surface = Surface(V, mesh_triangles(head[1]))
    for name, acc in made.items():
        mesh = acc.mesh
        assert mesh.n_vertices > 300 and np.all(np.isfinite(mesh.vertices))
        assert acc.ld.min() >= 0 and acc.ld.max() < mesh.n_vertices and len(np.unique(acc.ld)) == len(acc.ld)
        assert acc.st_accessory.shape == acc.st_face.shape and len(acc.st_accessory) >= 3
        # every connected piece has an LD point, so all of it follows the face
        labels = components(mesh.n_vertices, mesh_triangles(mesh))
        assert set(np.unique(labels)) == set(np.unique(labels[acc.ld]))
        # LD points rest on the skin (the shells at 0.3 mm, the bun's underside within 1 cm), outside it
        height = surface.closest(mesh.vertices[acc.ld]).signed_distance
        assert np.median(np.abs(height)) < (0.1 if name == "topknot" else 0.01), name
        assert np.mean(height > -0.005) > 0.95, name
    beard = made["beard"].mesh.vertices
    marks = find_landmarks(V)
    assert beard[:, 1].min() > marks.chin_y - 0.5 and beard[:, 2].max() > marks.nose_tip[2] - 0.4
    # deterministic
    again = DEFAULT_ACCESSORIES["moustache"](head[1])
    np.testing.assert_array_equal(again.mesh.vertices, made["moustache"].mesh.vertices)


@pytest.mark.parametrize("name", ["beard", "moustache", "topknot"])
def test_registered_back_and_following_the_jaw(makehuman_dir, head, made, name):
    base, face, base_index = head
    acc = made[name]
    rng = np.random.default_rng(5)
    sim = Similarity(1.03, Rotation.from_rotvec([0.02, -0.03, 0.01]).as_matrix(), np.array([0.03, -0.05, 0.04]))
    centre = acc.mesh.vertices.mean(axis=0)
    moved = sim.apply(acc.mesh.vertices - centre) + centre
    start = PolyMesh(moved, acc.mesh.loop_starts, acc.mesh.loop_totals, acc.mesh.corner_verts)
    st_moved = sim.apply(acc.st_accessory - centre) + centre
    reg = register_accessory(face, start, st=(st_moved, acc.st_face), ld=acc.ld, ks=acc.ks, kb=acc.kb)
    err = point_errors(reg.vertices, acc.mesh.vertices)
    assert err["mean"] < 0.15 * point_errors(moved, acc.mesh.vertices)["mean"] and err["mean"] < 0.01
    # open the jaw and smile: the accessory stays on the skin
    frame = face_unit(makehuman_dir, "jawOpen", base.n_vertices) + 0.8 * face_unit(makehuman_dir, "mouthSmileLeft",
                                                                                    base.n_vertices)
    u_face = frame[base_index]
    follower = AccessoryFollower.from_registration(reg)
    u = follower.follow(u_face)
    tris = mesh_triangles(face)
    rest, deformed = Surface(face.vertices, tris), Surface(face.vertices + u_face, tris)
    clear = clearance_change(rest, reg.vertices[acc.ld], deformed, reg.vertices[acc.ld] + u[acc.ld], near=0.05)
    assert clear["gap"] < 0.004 and clear["penetration"] < 0.004, clear
    # the accessory moves with the face, never more than it (no swinging cards)
    assert np.linalg.norm(u, axis=1).max() <= 1.01 * np.linalg.norm(u_face, axis=1).max()
    if name == "beard":        # the beard rides down with the jaw
        assert np.linalg.norm(u, axis=1).max() > 0.5 * np.linalg.norm(u_face, axis=1).max()


def test_faces_that_are_not_faces_are_refused():
    V = np.random.default_rng(0).normal(size=(50, 3))
    V[:, 2] -= 10 * (V[:, 1] == V[:, 1].max())          # not a head facing +Z
    cube = PolyMesh.from_polygons(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1],
                                            [1, 1, 1], [0, 1, 1.0]]),
                                  [[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 3, 7, 4]])
    with pytest.raises(InvalidInputError):
        DEFAULT_ACCESSORIES["beard"](cube)


def test_beard_made_for_one_face_conforms_to_another(makehuman_dir, head, made):
    """The paper's use: an accessory made for a generic face, fitted to a changed one. Open the jaw
    and puff the cheeks: registered with ``conform``, the beard's shell lands back on the skin."""
    base, face, base_index = head
    acc = made["beard"]
    changed = face.vertices + (face_unit(makehuman_dir, "jawOpen", base.n_vertices)
                               + face_unit(makehuman_dir, "cheekPuff", base.n_vertices))[base_index]
    other = PolyMesh(changed, face.loop_starts, face.loop_totals, face.corner_verts)
    surface = Surface(changed, mesh_triangles(other))
    before = surface.closest(acc.mesh.vertices[acc.ld]).signed_distance
    assert np.abs(before - acc.clearance).max() > 0.1          # the unfitted beard floats in and out (1 cm+)
    for rule in ("triangle", "vertex"):
        reg = register_accessory(other, acc.mesh, st=(acc.st_accessory, acc.st_face), ld=acc.ld, rule=rule,
                                 conform=acc.clearance, ks=acc.ks, kb=acc.kb)
        after = surface.closest(reg.vertices[acc.ld]).signed_distance
        assert np.percentile(np.abs(after - acc.clearance), 95) < 0.01, rule
        assert np.all(np.isfinite(reg.vertices))
