"""Geometry pieces of the default accessories: offset shells of skin regions, hair cards, bun and band."""

from __future__ import annotations

import numpy as np

from ...mesh import PolyMesh
from ...geometry.closest import vertex_normals


def region_shell(face: PolyMesh, tris: np.ndarray, vertex_mask: np.ndarray, lift: float) -> tuple[PolyMesh, np.ndarray]:
    """The face polygons whose corners are all in ``vertex_mask``, lifted ``lift`` along the normals.

    Returns ``(shell, face_vertex_of_shell_vertex)``: where each shell vertex came from, for ST/LD metadata.
    """
    normals = vertex_normals(face.vertices, tris)
    poly_mask = np.logical_and.reduceat(vertex_mask[face.corner_verts], face.loop_starts)
    shell, source = face.submesh(poly_mask)
    shell.groups = {}
    shell.corner_uvs = None
    shell.vertices = shell.vertices + lift * normals[source]
    return shell, source


def hair_cards(roots: np.ndarray, normals: np.ndarray, directions: np.ndarray, lengths: np.ndarray,
               width: float, segments: int = 4, droop: float = 0.3) -> PolyMesh:
    """One tapering card (a strip of quads ending in a triangle) per root, grown along ``directions``.

    Cards bend towards -Y by ``droop`` (fraction of their length) so that they hang like hair.
    ``roots, normals, directions (c, 3)``, ``lengths (c,)``.
    """
    c = len(roots)
    d = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    side = np.cross(d, normals)
    side /= np.maximum(np.linalg.norm(side, axis=1, keepdims=True), 1e-12)
    t = np.linspace(0.0, 1.0, segments + 1)
    down = np.array([0.0, -1.0, 0.0])
    # centre line: straight growth plus a quadratic droop
    centre = (roots[:, None, :] + lengths[:, None, None] * (t[None, :, None] * d[:, None, :]
              + droop * (t ** 2)[None, :, None] * down))
    half = 0.5 * width * (1 - t[:segments])                      # taper; the tip is a single vertex
    left = centre[:, :segments] - half[None, :, None] * side[:, None, :]
    right = centre[:, :segments] + half[None, :, None] * side[:, None, :]
    per = 2 * segments + 1
    verts = np.empty((c, per, 3))
    verts[:, 0:2 * segments:2] = left
    verts[:, 1:2 * segments:2] = right
    verts[:, -1] = centre[:, -1]
    # per card: quads between consecutive vertex pairs, then a triangle to the tip
    quads = np.array([[2 * k, 2 * k + 1, 2 * k + 3, 2 * k + 2] for k in range(segments - 1)], dtype=np.int64)
    tip = np.array([2 * segments - 2, 2 * segments - 1, per - 1], dtype=np.int64)
    base = np.arange(c, dtype=np.int64) * per
    polygons = [list(q + b) for b in base for q in quads] + [list(tip + b) for b in base]
    return PolyMesh.from_polygons(verts.reshape(-1, 3), polygons)


def frame_of(axis: np.ndarray) -> np.ndarray:
    """A right-handed orthonormal frame ``(3, 3)`` whose third column is ``axis``."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def bun(centre: np.ndarray, axis: np.ndarray, radius: float, height: float, rings: int = 14,
        sectors: int = 28, twist: float = 0.06) -> PolyMesh:
    """A hair bun: a squashed sphere with twisted grooves (``twist`` relative depth) around ``axis``."""
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]                    # pole-free rings
    phi = np.linspace(0, 2 * np.pi, sectors, endpoint=False)
    T, P = np.meshgrid(theta, phi, indexing="ij")
    groove = 1 + twist * np.sin(9 * P + 5 * T)
    local = np.stack([radius * groove * np.sin(T) * np.cos(P), radius * groove * np.sin(T) * np.sin(P),
                      height * np.cos(T)], axis=-1).reshape(-1, 3)
    local = np.concatenate([local, [[0, 0, height], [0, 0, -height]]])
    verts = centre + local @ frame_of(axis).T
    return PolyMesh.from_polygons(verts, _sphere_polygons(len(theta) - 1, sectors))


def torus(centre: np.ndarray, axis: np.ndarray, major: float, minor: float, rings: int = 32,
          sides: int = 10) -> PolyMesh:
    """A ring (hair band) around ``axis`` through ``centre``."""
    u = np.linspace(0, 2 * np.pi, rings, endpoint=False)
    v = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    U, W = np.meshgrid(u, v, indexing="ij")
    local = np.stack([(major + minor * np.cos(W)) * np.cos(U), (major + minor * np.cos(W)) * np.sin(U),
                      minor * np.sin(W)], axis=-1).reshape(-1, 3)
    verts = centre + local @ frame_of(axis).T
    i, j = np.meshgrid(np.arange(rings), np.arange(sides), indexing="ij")
    a = i * sides + j
    b = ((i + 1) % rings) * sides + j
    c = ((i + 1) % rings) * sides + (j + 1) % sides
    d = i * sides + (j + 1) % sides
    return PolyMesh.from_polygons(verts, np.stack([a, b, c, d], -1).reshape(-1, 4))


def _sphere_polygons(n_rings: int, sectors: int) -> list:
    """Quads between ``n_rings + 1`` rings of ``sectors`` vertices, and triangle fans to the two poles."""
    polys = []
    for r in range(n_rings):
        for s in range(sectors):
            a, b = r * sectors + s, r * sectors + (s + 1) % sectors
            polys.append([a, b, b + sectors, a + sectors])
    top, bottom = (n_rings + 1) * sectors, (n_rings + 1) * sectors + 1
    last = n_rings * sectors
    polys += [[top, (s + 1) % sectors, s] for s in range(sectors)]
    polys += [[bottom, last + s, last + (s + 1) % sectors] for s in range(sectors)]
    return polys


def merge(parts: list[PolyMesh]) -> tuple[PolyMesh, list[int]]:
    """One mesh from several; returns it and the first vertex index of each part."""
    offsets, verts, polys, v0 = [], [], [], 0
    for part in parts:
        offsets.append(v0)
        verts.append(part.vertices)
        polys += [list(p + v0) for p in part.polygons()]
        v0 += part.n_vertices
    return PolyMesh.from_polygons(np.concatenate(verts), polys), offsets


def root_cards(shell: PolyMesh, cards: PolyMesh, root: np.ndarray) -> PolyMesh:
    """Shell and hair cards as one mesh, the first corner of card ``k`` welded onto shell vertex ``root[k]``.

    Welding makes shell and cards one connected piece, so the shell's LD points carry the cards
    along through the accessory's basis: no per-card LD point, and a basis of shell size. The
    card's first corner sits half a width beside its root: it is moved onto the root, then welded.
    """
    merged, (_, cards_start) = merge([shell, cards])
    per = cards.n_vertices // len(root)
    first = cards_start + np.arange(len(root)) * per
    merged.vertices[first] = shell.vertices[root]
    return weld(merged, first, root)[0]


def weld(mesh: PolyMesh, source: np.ndarray, target: np.ndarray) -> tuple[PolyMesh, np.ndarray]:
    """Replace vertices ``source`` by ``target`` in every polygon and drop the replaced vertices.

    Returns ``(mesh, new_index_of_old_vertex)`` (``-1`` for dropped vertices).
    """
    remap = np.arange(mesh.n_vertices)
    remap[source] = target
    keep = np.ones(mesh.n_vertices, dtype=bool)
    keep[source] = False
    new_index = np.full(mesh.n_vertices, -1, dtype=np.int64)
    new_index[keep] = np.arange(int(keep.sum()))
    corners = new_index[remap[mesh.corner_verts]]
    return PolyMesh(mesh.vertices[keep], mesh.loop_starts, mesh.loop_totals, corners), new_index
