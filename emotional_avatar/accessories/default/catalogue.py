"""The default accessories (full beard, moustache, topknot with band, eyebrows), made from the face mesh itself.

No facial-hair or topknot mesh with a usable licence exists, so these are generated: a thin shell
lifted off a skin region chosen relative to :func:`find_landmarks`, with tapering hair cards rooted
on it (beard, moustache), or a grooved bun with a band on the crown (topknot); the eyebrows' shells
are laid out along brow curves above the eyes (``brows.py``), with short hairs lying along them. Each comes with ST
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
from ...geometry.closest import Surface, vertex_normals
from ..feature_points import farthest_point_sample
from .brows import BrowGuide, find_eye_centres, guides_from_eyes, guides_from_landmarks, half_thickness, \
    onto_front_skin, smooth_curve
from .landmarks import FaceLandmarks, find_landmarks
from .strands import bun, hair_cards, merge, region_shell, root_cards, torus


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
    """Shell over ``region`` plus ``strands`` hair cards, each rooted at (welded to) a shell vertex."""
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
    mesh = root_cards(shell, cards, root)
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


def brow_shell(surface: Surface, guide: BrowGuide, face_height: float, lift: float, along: int = 41,
               across: int = 7) -> tuple[PolyMesh, np.ndarray, np.ndarray]:
    """A grid of quads over one brow, ``along x across`` vertices, lifted ``lift`` off the skin.

    Laid out in the front view along the guide's (smoothed) centre line, ``across`` rows spanning the
    brow's thickness, then dropped onto the skin: a brow-shaped shell whatever the face's tessellation.
    Returns ``(shell, skin points (n, 3) under the vertices, skin normals (n, 3))``; vertex
    ``i * across + j`` is step ``i`` along (inner to outer end), row ``j`` across (lower to upper edge).
    """
    centre = smooth_curve(guide.centre, along)
    tangent = np.gradient(centre[:, :2], axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    up = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    up *= np.sign(up[:, 1:2]) + (up[:, 1:2] == 0)                  # across the brow, towards the forehead
    t, s = np.linspace(0.0, 1.0, along), np.linspace(-1.0, 1.0, across)
    xy = centre[:, None, :2] + (s[None, :, None] * half_thickness(t, face_height)[:, None, None]) * up[:, None]
    skin = onto_front_skin(surface, xy.reshape(-1, 2))
    normals = np.einsum("ij,ijd->id", skin.weights, surface.normals[surface.F[skin.triangle]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    i, j = np.meshgrid(np.arange(along - 1), np.arange(across - 1), indexing="ij")
    a = (i * across + j).ravel()
    quads = np.stack([a, a + across, a + across + 1, a + 1], axis=1)
    vertices = skin.point + lift * normals
    first = np.cross(vertices[across] - vertices[0], vertices[1] - vertices[0])
    if first @ normals[0] < 0:                 # a right brow runs towards -x: turn its quads to face out
        quads = quads[:, ::-1]
    return PolyMesh.from_polygons(vertices, quads), skin.point, normals


def brow_hair_directions(shell: PolyMesh, normals: np.ndarray, root: np.ndarray, angle: np.ndarray,
                         along: int, across: int, rise: float = 0.12) -> np.ndarray:
    """Growth directions ``(c, 3)`` of brow hairs at shell vertices ``root``, lying on the skin.

    ``shell`` is made of brow grids of ``along x across`` vertices (:func:`brow_shell`), one after the other.
    ``angle`` (radians) turns each hair from the brow's length (lateral, away from the nose) towards
    the forehead; ``rise`` lifts it a little off the skin, as real brow hair does not lie quite flat.
    """
    grids = shell.vertices.reshape(-1, along, across, 3)          # one grid per brow
    lengthwise = np.gradient(grids, axis=1).reshape(-1, 3)[root]
    upwards = np.gradient(grids, axis=2).reshape(-1, 3)[root]
    n = normals[root]
    lengthwise -= np.einsum("ij,ij->i", lengthwise, n)[:, None] * n
    lengthwise /= np.linalg.norm(lengthwise, axis=1, keepdims=True)
    crosswise = np.cross(n, lengthwise)                              # on the skin, across the brow
    crosswise *= np.sign(np.einsum("ij,ij->i", crosswise, upwards))[:, None]
    return np.cos(angle)[:, None] * lengthwise + np.sin(angle)[:, None] * crosswise + rise * n


def keep_above_skin(surface: Surface, points: np.ndarray, height: float) -> np.ndarray:
    """``points`` with any that lie lower than ``height`` above the skin moved out to that height."""
    skin = surface.closest(points)
    low = skin.signed_distance < height
    normal = np.einsum("ij,ijd->id", skin.weights[low], surface.normals[surface.F[skin.triangle[low]]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    out = points.copy()
    out[low] = skin.point[low] + height * normal
    return out


def make_eyebrows(face: PolyMesh, strands: int = 400, seed: int = 3, brow_landmarks: dict | None = None,
                  eye_centres: np.ndarray | None = None) -> DefaultAccessory:
    """Two eyebrows for ``face`` (facing +Z, +Y up): thin brow-shaped shells with short dark hairs lying
    along them, ``strands`` per brow.

    Placed by ``brow_landmarks`` (FaceMesh ids -> positions, see :func:`guides_from_landmarks`) when
    given, else above ``eye_centres (2, 3)``, else above the eye sockets found in the mesh.
    The hairs grow from the roots laterally and a little up: steeply at the brow's head, flatter
    along its body and tail, the upper rows flatter than the lower ones (the herringbone of real
    brows). The same random hairs go on both brows, mirrored, so a symmetric face gets symmetric brows.
    """
    V = face.vertices
    marks = find_landmarks(V)
    h = marks.face_height
    if brow_landmarks is not None:
        guides = guides_from_landmarks(brow_landmarks)
    else:
        guides = guides_from_eyes(find_eye_centres(V, marks) if eye_centres is None else eye_centres, h)
    surface = Surface(V, mesh_triangles(face))
    lift, along, across = 0.004 * h, 41, 7
    shells = [brow_shell(surface, guide, h, lift, along, across) for guide in guides]
    shell, (_, left_start) = merge([piece for piece, _, _ in shells])
    skin = np.concatenate([points for _, points, _ in shells])
    normals = np.concatenate([n for _, _, n in shells])

    rng = np.random.default_rng(seed)
    # roots spread evenly over the brow's area: a step along is chosen by the brow's thickness there
    t = np.linspace(0.0, 1.0, along)
    weight = half_thickness(t, h) / half_thickness(t, h).sum()
    step, row = rng.choice(along, size=strands, p=weight), rng.integers(0, across, size=strands)
    s = np.linspace(-1.0, 1.0, across)[row]
    angle = np.radians(np.interp(t[step], [0.0, 0.12, 0.35, 1.0], [70.0, 35.0, 18.0, 10.0]) - 10.0 * s
                       + rng.normal(scale=8.0, size=strands))
    lengths = rng.uniform(0.07, 0.11, strands) * h
    root = np.concatenate([step * across + row, left_start + step * across + row])
    direction = brow_hair_directions(shell, normals, root, np.tile(angle, 2), along, across)
    cards = hair_cards(shell.vertices[root], normals[root], direction, np.tile(lengths, 2), 0.010 * h,
                       segments=2, droop=0.0)
    cards.vertices = keep_above_skin(surface, cards.vertices, lift)
    mesh = root_cards(shell, cards, root)

    # ST: four well-spread skin points under each brow; LD: every shell vertex, on the skin
    st = np.concatenate([start + farthest_point_sample(piece.vertices, 4)
                         for start, (piece, _, _) in zip((0, left_start), shells)])
    return DefaultAccessory("eyebrows", mesh, np.arange(shell.n_vertices), skin[st], skin[st],
                            (0.035, 0.025, 0.018),
                            {"shell": (0, shell.n_vertices), "cards": (shell.n_vertices, mesh.n_vertices - shell.n_vertices)},
                            clearance=lift)


DEFAULT_ACCESSORIES = {"beard": make_beard, "moustache": make_moustache, "topknot": make_topknot,
                       "eyebrows": make_eyebrows}
