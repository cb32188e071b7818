"""The rig stored with the .blend: validated JSON, and a mesh edited after set-up is detected."""

import numpy as np
import pytest

from emotional_avatar.animation.rig import AvatarRig, MeshChangedError
from emotional_avatar.animation.defaults import DEFAULT_SETS_PATH
from emotional_avatar.animation.displacements import read_document
from emotional_avatar.animation.patterns import avatar_patterns, shape_key_offsets
from emotional_avatar.animation.defaults import expression_library, load_default_sets
from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.errors import InvalidInputError
from emotional_avatar.mesh import PolyMesh


@pytest.fixture(scope="module")
def head_and_rig():
    head = load_default_avatar().head
    handles = np.array(read_document(DEFAULT_SETS_PATH)["provenance"]["handle_vertices"])
    fixed = np.flatnonzero(head.vertices[:, 1] < head.vertices[:, 1].min() + 0.3)
    return head, AvatarRig.create(head, handles, fixed)


def test_json_round_trip(head_and_rig):
    head, rig = head_and_rig
    again = AvatarRig.from_json(rig.to_json())
    assert np.array_equal(again.handle_vertices, rig.handle_vertices)
    assert again.mesh_fingerprint == rig.mesh_fingerprint
    again.check(head)


@pytest.mark.parametrize("damage, message", [
    (lambda d: d.replace('"version": 1', '"version": 7'), "unknown format"),
    (lambda d: d[:-10], "not JSON"),
    (lambda d: d.replace('"n_vertices": 4328', '"n_vertices": 10'), "invalid handle vertices"),
    (lambda d: d.replace('"ks": 0.1', '"ks": "soft"'), "malformed"),
])
def test_damaged_rig_data_is_refused_with_a_reason(head_and_rig, damage, message):
    _, rig = head_and_rig
    with pytest.raises(InvalidInputError, match=message):
        AvatarRig.from_json(damage(rig.to_json()))


def test_edited_mesh_is_detected(head_and_rig):
    head, rig = head_and_rig
    moved = head.vertices.copy()
    moved[123] += 0.01
    edited = PolyMesh(moved, head.loop_starts, head.loop_totals, head.corner_verts)
    with pytest.raises(MeshChangedError, match="edited after Avatar Set-up"):
        rig.check(edited)
    fewer = PolyMesh.from_triangles(head.vertices[:100], [[0, 1, 2]])
    with pytest.raises(MeshChangedError, match="vertices"):
        rig.fit_basis(fewer)


def test_shape_keys_are_the_basis_applied_to_the_retargeted_peaks(head_and_rig):
    head, rig = head_and_rig
    sets, details = load_default_sets()
    basis = rig.fit_basis(head)
    patterns = avatar_patterns(expression_library(), rig.handle_positions(head))
    offsets = shape_key_offsets(basis, patterns)
    assert set(offsets) == {"EA happy", "EA angry", "EA surprised", "EA sad",
                            "EA detail brow narrow", "EA detail mouth open"}
    # the default sets were authored on this very head: retargeting is the identity and the
    # key reproduces the peak exactly at the handles, and nothing moves in the fixed region
    happy = offsets["EA happy"]
    assert np.allclose(happy[rig.handle_vertices], sets["happy"].peak, atol=1e-5)
    assert np.abs(happy[rig.fixed_vertices]).max() == 0
    # linear: the key of a sum is the sum of the keys
    both = basis.apply(patterns["EA happy"] + patterns["EA sad"])
    assert np.allclose(both, offsets["EA happy"] + offsets["EA sad"], atol=1e-5)
