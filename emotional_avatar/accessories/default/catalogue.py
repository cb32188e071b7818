"""The default accessories (full beard, moustache, topknot with band), made from the face mesh itself.

No facial-hair or topknot mesh with a usable licence exists, so these are generated: a thin shell
lifted off a skin region chosen relative to :func:`find_landmarks`, with tapering hair cards rooted
on it (beard, moustache), or a grooved bun with a band on the crown (topknot). Each comes with ST
points (shell vertices and the skin points they were lifted from) and LD points (every vertex
lying on the skin layer), so it registers and follows by the same method as any accessory.
Deterministic: the same face and seed give the same mesh.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...deform import mesh_triangles
from ...errors import InvalidInputError
from ...mesh import PolyMesh
from ..closest import Surface, vertex_normals
from ..feature_points import farthest_point_sample
from .landmarks import FaceLandmarks, find_landmarks
from .strands import bun, hair_cards, merge, region_shell, torus, weld


@dataclass
class DefaultAccessory:
    """A generated accessory: mesh, feature points, and a colour for its material."""

    name: str
    mesh: PolyMesh
    ld: np.ndarray                         # (k,) int64 LD vertex indices
    # ST pairs: points in the accessory's frame (as generated; move them with the mesh) and the face
    # points they belong on. Generated in place, the two coincide: registering the accessory on a
    # changed face, or after moving it, brings these points back onto their face points.
    st_accessory: np.ndarray               # (g, 3)
    st_face: np.ndarray                    # (g, 3)
    colour: tuple = (0.09, 0.06, 0.04)     # linear RGB
    parts: dict = field(default_factory=dict)   # part name -> (first vertex, vertex count)
    # thin-shell weights to register it with. Hair cards hang from single shell vertices: the
    # bending term would swing them to cancel the shell's curvature at the root (seen: 4 cm swings
    # for a 1.6 cm jaw opening), while the membrane term alone carries each card along with its root.
    ks: float = 1.0
    kb: float = 0.0
    # height of the LD layer above the skin: pass as ``conform`` to fit it onto another face
    clearance: float = 0.0


def beard_region(V: np.ndarray, marks: FaceLandmarks) -> np.ndarray:
    """Vertex mask of a full beard: chin, jaw, lower cheeks up to sideburns, a little under the jaw; not the lips."""
    h = marks.face_height
    x = np.abs(V[:, 0] - marks.nose_tip[0]) / marks.half_width
    # the upper edge rises from just above the mouth at the centre to the sideburns at the ears
    top = marks.mouth_y + 0.3 * h + np.clip(x - 0.3, 0, None) * 1.6 * h
    front = V[:, 2] > marks.centre[2] - 0.05 * h
    under = V[:, 1] > marks.chin_y - 0.25 * h
    lips = (x < 0.36) & (np.abs(V[:, 1] - marks.mouth_y) < 0.13 * h) & (V[:, 2] > marks.nose_tip[2] - 0.35 * h)
    return front & under & (V[:, 1] < top) & ~lips


def moustache_region(V: np.ndarray, marks: FaceLandmarks) -> np.ndarray:
    """Vertex mask of a moustache: the upper lip between the nose and the mouth, out to the mouth corners."""
    h = marks.face_height
    x = np.abs(V[:, 0] - marks.nose_tip[0]) / marks.half_width
    band = (V[:, 1] > marks.mouth_y + 0.08 * h - 0.25 * h * np.clip(x - 0.15, 0, None)) & \
           (V[:, 1] < marks.mouth_y + 0.3 * h)
    return band & (x < 0.42) & (V[:, 2] > marks.nose_tip[2] - 0.45 * h)


def _hairy(face: PolyMesh, name: str, region: np.ndarray, strands: int, length: tuple, width: float,
           down: float, droop: float, seed: int, colour) -> DefaultAccessory:
    """Shell over ``region`` plus ``strands`` hair cards, each rooted at (welded to) a shell vertex.

    Welding makes shell and cards one connected piece, so the shell's LD points carry the cards
    along through the accessory's basis: no per-card LD point, and a basis of shell size.
    """
    tris = mesh_triangles(face)
    h = find_landmarks(face.vertices).face_height
    lift = 0.004 * h
    shell, source = region_shell(face, tris, region, lift)
    if shell.n_polygons == 0:
        raise InvalidInputError(f"no skin region for the {name} on this mesh (does it face +Z with +Y up?)")
    rng = np.random.default_rng(seed)
    snormals = vertex_normals(shell.vertices, mesh_triangles(shell))
    root = rng.choice(shell.n_vertices, size=strands)
    normals = snormals[root]
    # grow out of the skin and downwards, with some scatter so the cards do not look combed
    direction = normals + down * np.array([0.0, -1.0, 0.0]) + rng.normal(scale=0.3, size=(strands, 3))
    lengths = rng.uniform(length[0], length[1], strands) * h
    cards = hair_cards(shell.vertices[root], normals, direction, lengths, width * h, segments=3, droop=droop)
    merged, (_, cards_start) = merge([shell, cards])
    per = cards.n_vertices // strands
    first = cards_start + np.arange(strands) * per
    # the card's first corner sits half a width beside the root: move it onto the root, then weld
    merged.vertices[first] = shell.vertices[root]
    mesh, new_index = weld(merged, first, root)
    ld = np.arange(shell.n_vertices)
    st = farthest_point_sample(shell.vertices, min(8, shell.n_vertices))
    return DefaultAccessory(name, mesh, ld, face.vertices[source[st]], face.vertices[source[st]], colour,
                            {"shell": (0, shell.n_vertices),
                             "cards": (shell.n_vertices, mesh.n_vertices - shell.n_vertices)}, clearance=lift)


def make_beard(face: PolyMesh, strands: int = 1000, seed: int = 0) -> DefaultAccessory:
    """A full beard for ``face`` (facing +Z, +Y up)."""
    region = beard_region(face.vertices, find_landmarks(face.vertices))
    return _hairy(face, "beard", region, strands, (0.06, 0.14), 0.06, down=0.9, droop=0.25, seed=seed,
                  colour=(0.08, 0.05, 0.03))


def make_moustache(face: PolyMesh, strands: int = 300, seed: int = 1) -> DefaultAccessory:
    """A moustache for ``face`` (facing +Z, +Y up)."""
    region = moustache_region(face.vertices, find_landmarks(face.vertices))
    return _hairy(face, "moustache", region, strands, (0.05, 0.1), 0.04, down=1.2, droop=0.15, seed=seed,
                  colour=(0.08, 0.05, 0.03))


def make_topknot(face: PolyMesh, seed: int = 2) -> DefaultAccessory:
    """A topknot for ``face``: a grooved bun on the crown, tilted back, with a band around its base."""
    V = face.vertices
    marks = find_landmarks(V)
    h = marks.face_height
    surface = Surface(V, mesh_triangles(face))
    # the crown: the skin point farthest along up-and-slightly-back from the head's centre
    up = np.array([0.0, 1.0, -0.45])
    up /= np.linalg.norm(up)
    anchor_vertex = int(np.argmax((V - marks.centre) @ up))
    anchor = V[anchor_vertex]
    axis = surface.normals[anchor_vertex] + up
    axis /= np.linalg.norm(axis)
    radius, height = 0.42 * h, 0.32 * h
    # the bun's underside touches the crown at the anchor; the band hugs the bun a quarter up
    knot = bun(anchor + 1.02 * height * axis, axis, radius, height)
    band = torus(anchor + 0.27 * height * axis, axis, 0.62 * radius, 0.09 * radius)
    mesh, (knot_start, band_start) = merge([knot, band])
    gap = np.abs(surface.closest(mesh.vertices).signed_distance)
    # LD: the bun's underside and the band's inner ring, the parts that rest on the scalp
    ld = np.flatnonzero(gap <= 0.12 * h)
    for start, count in ((knot_start, knot.n_vertices), (band_start, band.n_vertices)):
        part = np.arange(start, start + count)
        if not np.isin(part, ld).any():
            ld = np.append(ld, part[np.argmin(gap[part])])
    st_idx = ld[farthest_point_sample(mesh.vertices[ld], min(6, len(ld)))]
    st_face = surface.closest(mesh.vertices[st_idx]).point
    return DefaultAccessory("topknot", mesh, np.unique(ld), st_face, st_face, (0.06, 0.04, 0.03),
                            {"bun": (knot_start, knot.n_vertices), "band": (band_start, band.n_vertices)})


DEFAULT_ACCESSORIES = {"beard": make_beard, "moustache": make_moustache, "topknot": make_topknot}
