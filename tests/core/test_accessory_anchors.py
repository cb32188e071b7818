"""Named accessories anchored to the face's landmarks (its handles) in the fit without ST points."""

import numpy as np
import pytest

from emotional_avatar.accessories import register_accessory
from emotional_avatar.accessories.anchors import face_anchors
from emotional_avatar.accessories.default import DEFAULT_ACCESSORIES
from emotional_avatar.avatar.default import load_default_avatar
from emotional_avatar.handles.layout import HANDLE_LANDMARKS
from emotional_avatar.mesh import PolyMesh
from emotional_avatar.templates.avatar import default_handle_vertices

from accessory_bench import bench


@pytest.fixture(scope="module")
def avatar():
    avatar = load_default_avatar()
    marks = {int(i): avatar.head.vertices[v] for i, v in zip(HANDLE_LANDMARKS, default_handle_vertices())}
    return avatar.head, marks


def _registered(head, made, name, landmarks, seed):
    height = np.ptp(head.vertices[:, 1])
    truth = made.mesh.vertices
    start = bench().perturbation(np.random.default_rng(seed), truth.mean(axis=0), height).apply(truth)
    mesh = PolyMesh(start, made.mesh.loop_starts, made.mesh.loop_totals, made.mesh.corner_verts)
    reg = register_accessory(head, mesh, name=name, landmarks=landmarks, ks=made.ks, kb=made.kb)
    return np.linalg.norm(reg.vertices - truth, axis=1).mean() / height, reg


def test_brows_and_moustache_get_anchors_and_other_names_none(avatar):
    head, marks = avatar
    brows = DEFAULT_ACCESSORIES["eyebrows"](head).mesh.vertices
    anchors = face_anchors("Eyebrows", brows, marks)
    assert len(anchors) == 2 and {np.sign(a.target[0]) for a in anchors} == {-1.0, 1.0}
    for a in anchors:                     # each brow's vertices, anchored to its own side's landmarks
        assert np.all(np.sign(brows[a.vertices, 0]) == np.sign(a.target[0]))
    assert len(face_anchors("moustache", brows, marks)) == 2
    assert face_anchors("short02", brows, marks) == [] and face_anchors("Eyebrows", brows, {}) == []


def test_the_brow_landmarks_keep_dropped_brows_over_the_eyes(avatar):
    """The default brows (made on the FaceMesh brow contours), dropped 4 deg / 3 % / 2 % off: the skin alone
    lets them slide; anchored, they come back."""
    head, marks = avatar
    made = DEFAULT_ACCESSORIES["eyebrows"](head, brow_landmarks={i: marks[i] for i in marks})
    free = [_registered(head, made, "eyebrows", None, seed)[0] for seed in (0, 1)]
    anchored = [_registered(head, made, "eyebrows", marks, seed) for seed in (0, 1)]
    assert all(reg.report["anchors"] == 2 and reg.report["converged"] for _, reg in anchored)
    assert np.mean([e for e, _ in anchored]) < 0.5 * np.mean(free)
