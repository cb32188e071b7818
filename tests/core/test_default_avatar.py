"""The default avatar built by set-up: a clean head and neck, eyes, face units."""

import numpy as np
import pytest

from emotional_avatar.avatar import build_default_avatar, load_default_avatar
from emotional_avatar.avatar.default import boundary_vertices, largest_component, BODY_VERTEX_COUNT
from emotional_avatar.avatar.eyes import fit_sphere, uv_sphere
from emotional_avatar.errors import InvalidInputError, MissingAssetError


@pytest.fixture(scope="module")
def avatar():
    return load_default_avatar()


def test_head_is_one_piece_of_skin_only(avatar, base_mesh):
    head = avatar.head
    assert 3000 < head.n_vertices < 6000
    assert avatar.base_index.max() < BODY_VERTEX_COUNT               # no helper geometry
    assert largest_component(head).all()                             # one connected piece
    in_base = head.vertices + avatar.origin_in_base                 # back in base.obj's coordinates
    same = np.isclose(in_base[:, [0, 2]], base_mesh.vertices[avatar.base_index][:, [0, 2]])
    assert same.all()                                                # only the neck ring's y moved


def test_the_origin_is_the_neck_pivot(avatar):
    """A head turn about the origin is a turn about the neck: the object's Location need not change."""
    from emotional_avatar.animation.rig import neck_pivot

    assert np.allclose(neck_pivot(avatar.head.vertices), 0, atol=1e-9)
    assert 5.5 < avatar.origin_in_base[1] < 6.0                       # MakeHuman's neck, 0.58 m above its origin
    assert abs(avatar.origin_in_base[0]) < 0.05                       # on the midline


def test_only_open_boundary_is_a_flat_neck_cut(avatar):
    ring = boundary_vertices(avatar.head)
    y = avatar.head.vertices[ring, 1]
    assert len(ring) > 20 and np.ptp(y) < 1e-9                        # one flat cut ...
    assert y[0] < avatar.head.vertices[:, 1].min() + 1e-9            # ... at the bottom


def test_eyes_sit_symmetric_in_the_sockets(avatar):
    left, right = avatar.eye_centres
    assert left[0] > 0 > right[0]
    assert np.allclose(left * [-1, 1, 1], right, atol=1e-6)
    assert 0.1 < avatar.eye_radius < 0.2                              # ~1.2-1.5 cm in decimetres


def test_face_units_are_the_52_arkit_shapes(avatar):
    assert len(avatar.face_units) == 52
    assert {"jawOpen", "mouthSmileLeft", "browInnerUp", "eyeBlinkRight"} <= set(avatar.face_units)
    jaw = avatar.face_unit_dense("jawOpen")
    chin = avatar.head.vertices[:, 1] < np.percentile(avatar.head.vertices[:, 1], 30)
    assert jaw[chin, 1].min() < -0.2                                   # the jaw drops


def test_sphere_fit_recovers_a_known_sphere():
    sphere = uv_sphere(0.7)
    centre, radius = fit_sphere(sphere.vertices + [1.0, 2.0, 3.0])
    assert np.allclose(centre, [1, 2, 3]) and np.isclose(radius, 0.7)


def test_missing_or_corrupt_avatar_file(tmp_path, monkeypatch):
    monkeypatch.setenv("EMOTIONAL_AVATAR_DATA", str(tmp_path))
    with pytest.raises(MissingAssetError, match="scripts/setup.sh"):
        load_default_avatar()
    bad = tmp_path / "avatar" / "default_head.npz"
    bad.parent.mkdir()
    bad.write_bytes(b"not an npz")
    with pytest.raises(InvalidInputError, match="run set-up again"):
        load_default_avatar()


def test_build_from_the_shared_sources_matches_the_installed_avatar(tmp_path, makehuman_dir, avatar):
    source = tmp_path / "makehuman"
    source.mkdir()
    (source / "base.obj").symlink_to(makehuman_dir / "base" / "base.obj")
    (source / "basemesh_vertex_groups.json").symlink_to(makehuman_dir / "base" / "basemesh_vertex_groups.json")
    (source / "faceunits_arkit").symlink_to(makehuman_dir / "base" / "faceunits_arkit")
    rebuilt = load_default_avatar(build_default_avatar(source, tmp_path / "head.npz"))
    assert np.array_equal(rebuilt.head.vertices, avatar.head.vertices)
    assert np.array_equal(rebuilt.face_units["jawOpen"][1], avatar.face_units["jawOpen"][1])


def test_the_inside_of_the_mouth_is_found_behind_the_lips(avatar):
    """The mouth bag: a few hundred polygons between the mouth corners, behind the lips, facing inwards;
    none of the outer face (seen from the front with the mouth closed, nothing of it shows)."""
    head = avatar.head
    mouth = avatar.mouth_polygons
    assert 200 < len(mouth) < 800
    corners = np.repeat(np.arange(head.n_polygons), head.loop_totals)
    centres = np.array([np.bincount(corners, head.vertices[head.corner_verts, k]) / head.loop_totals
                        for k in range(3)]).T
    face_front = head.vertices[:, 2].max()                         # the nose tip
    lips = centres[mouth]
    assert np.abs(lips[:, 0]).max() < 0.6                            # within the cheeks
    assert lips[:, 2].max() < face_front - 0.05                      # behind the front of the face
    outer = np.setdiff1d(np.arange(head.n_polygons), mouth)
    chin_and_lips = outer[(np.abs(centres[outer, 0]) < 0.2) & (centres[outer, 2] > face_front - 0.3)]
    assert len(np.intersect1d(chin_and_lips, mouth)) == 0 and len(chin_and_lips) > 10
    # symmetric, as the mesh is: every mouth polygon's mirror image is a mouth polygon too
    mirrored = lips * [-1, 1, 1]
    nearest = np.min(np.linalg.norm(mirrored[:, None] - lips[None], axis=2), axis=1)
    assert np.percentile(nearest, 95) < 0.02
