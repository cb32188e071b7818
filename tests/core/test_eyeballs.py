"""The eyes' shape keys in the core: gaze turns of the eyeball, blink lids that stay outside it."""

import numpy as np
import pytest

from emotional_avatar.animation.patterns import GAZE_KEY_DEGREES, GAZE_KEYS
from emotional_avatar.avatar import load_default_avatar
from emotional_avatar.avatar.eyes import GAZE_DIRECTIONS, gaze_offsets, uv_sphere
from emotional_avatar.avatar.lids import (blink_offsets, keep_lids_outside, outward_skin_inside,
                                          vertex_normals, sclera_showing)
from emotional_avatar.errors import InvalidInputError

#: viewers in front of the face (core frame: +z forward, +y up, +x the avatar's left)
VIEWS = {"front": (0, 0, 1), "above": (0, 0.42, 0.9), "below": (0, -0.34, 0.94),
         "from +x": (0.5, 0, 0.87), "from -x": (-0.5, 0, 0.87)}


@pytest.fixture(scope="module")
def avatar():
    return load_default_avatar()


@pytest.fixture(scope="module")
def triangles(avatar):
    return avatar.head.triangulate()[0]


def test_gaze_offsets_turn_the_pole_the_named_way_and_keep_the_sphere():
    sphere = uv_sphere(0.15)
    offsets = gaze_offsets(sphere.vertices, GAZE_KEY_DEGREES)
    assert set(offsets) == set(GAZE_KEYS) == set(GAZE_DIRECTIONS)
    pole = sphere.vertices[0]                                        # uv_sphere's front pole, +z
    assert pole[2] > 0 and np.allclose(pole[:2], 0)
    for name, towards in GAZE_DIRECTIONS.items():
        turned = sphere.vertices + offsets[name]
        assert np.allclose(np.linalg.norm(turned, axis=1), 0.15)     # a rotation about the centre
        direction = turned[0] / 0.15
        assert np.degrees(np.arccos(direction[2])) == pytest.approx(GAZE_KEY_DEGREES)
        assert direction @ np.asarray(towards) == pytest.approx(np.sin(np.radians(GAZE_KEY_DEGREES)))
    assert (sphere.vertices + offsets["left"])[0, 0] > 0              # the avatar's own left is +x
    assert (sphere.vertices + offsets["up"])[0, 1] > 0                # up is +y
    assert np.allclose(offsets["left"] * [-1, 1, 1], offsets["right"][_mirror(sphere.vertices)])


def _mirror(v):
    """Index of each vertex's mirror image across x = 0."""
    target = v * [-1, 1, 1]
    return np.argmin(((v[None] - target[:, None]) ** 2).sum(-1), axis=1)


@pytest.mark.parametrize("side", ["left", "right"])
def test_the_blink_closes_the_eye_from_every_view(avatar, triangles, side):
    """Rest: a fifth of the eyeball shows; half-closed: less; at 1 the lids cover it from all five views."""
    centre = avatar.eye_centres[0 if side == "left" else 1]
    idx, delta = blink_offsets(avatar, side)
    dense = np.zeros_like(avatar.head.vertices)
    dense[idx] = delta
    other = avatar.eye_centres[1 if side == "left" else 0]
    assert sclera_showing(avatar.head.vertices + dense, triangles, other, avatar.eye_radius, VIEWS["front"]) == \
        pytest.approx(sclera_showing(avatar.head.vertices, triangles, other, avatar.eye_radius, VIEWS["front"]))
    seen = {w: [sclera_showing(avatar.head.vertices + w * dense, triangles, centre, avatar.eye_radius, v)
                for v in VIEWS.values()] for w in (0.0, 0.5, 1.0)}
    assert min(seen[0.0]) > 0.12
    assert max(seen[0.5]) < 0.5 * min(seen[0.0])
    assert max(seen[1.0]) == 0.0
    for w in np.linspace(0.05, 1.0, 20):                   # the skin one sees never sinks into the eyeball
        shape = avatar.head.vertices + w * dense
        inside = outward_skin_inside(shape, triangles, centre, avatar.eye_radius, margin=0.0)
        # on the way (a key is a straight path) the two margin vertices where the lids meet, edge-on to
        # the eyeball, graze it by < 2% of the radius at 0.7-0.8; at 1 nothing is inside
        depth = np.linalg.norm(shape[inside] - centre, axis=1) / avatar.eye_radius
        assert inside.sum() <= 2 and (depth > 0.98).all(), (w, depth)
    assert not outward_skin_inside(avatar.head.vertices + dense, triangles, centre, avatar.eye_radius).any()


def test_a_lid_sunk_into_the_eyeball_shows_the_sclera_and_the_correction_covers_it(avatar, triangles):
    """The closed lid's skin in front of the eye pushed radially to 0.9 r: the sphere pokes through the lid;
    ``keep_lids_outside`` puts the skin back outside, and the lids cover the eye again."""
    centre, r = avatar.eye_centres[0], avatar.eye_radius
    rest = avatar.head.vertices
    idx, delta = blink_offsets(avatar, "left")
    closed = rest.copy()
    closed[idx] += delta
    rel = closed - centre
    dist = np.linalg.norm(rel, axis=1)
    facing_out = (vertex_normals(closed, triangles) * rel).sum(axis=1) > 0          # the lid's skin, not its lining
    lid = np.isin(np.arange(len(rest)), idx) & facing_out & (rel[:, 2] > 0.5 * r) & (dist < 1.3 * r)
    assert lid.sum() > 20
    sunk = closed.copy()
    sunk[lid] = centre + rel[lid] * (0.9 * r / dist[lid])[:, None]
    assert sclera_showing(sunk, triangles, centre, r, VIEWS["front"]) > 0.05
    assert outward_skin_inside(sunk, triangles, centre, r).sum() >= lid.sum() // 2
    fixed = rest + keep_lids_outside(rest, sunk - rest, triangles, centre, r, margin=0.03)
    out = np.linalg.norm(fixed[lid] - centre, axis=1) >= 1.03 * r - 1e-9
    assert out.mean() > 0.8              # the rest: where the sunk patch meets the skin, edge-on to the eyeball
    assert max(sclera_showing(fixed, triangles, centre, r, v) for v in VIEWS.values()) < 0.01   # a ray or two
    untouched = ~np.isin(np.arange(len(rest)), np.flatnonzero(lid))
    assert np.array_equal(fixed[untouched], sunk[untouched])          # only the sunk skin moved


def test_bad_lid_input_is_a_clear_error(avatar, triangles):
    rest = avatar.head.vertices
    with pytest.raises(InvalidInputError):
        keep_lids_outside(rest, rest[:10], triangles, avatar.eye_centres[0], avatar.eye_radius)
    with pytest.raises(InvalidInputError):
        keep_lids_outside(rest, np.zeros_like(rest), triangles, avatar.eye_centres[0], 0.0)
    with pytest.raises(InvalidInputError):
        blink_offsets(avatar, "L")
