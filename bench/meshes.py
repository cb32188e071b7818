"""Benchmark meshes: cuts of the MakeHuman base mesh and a linear quad subdivision to reach a vertex count."""

from __future__ import annotations

import numpy as np

from emotional_avatar.mesh import PolyMesh

BODY_VERTEX_COUNT = 13380


def top_cut(base: PolyMesh, n_target: int) -> PolyMesh:
    """Skin polygons above the height that keeps about ``n_target`` vertices (head first, then down)."""
    skin_y = np.sort(base.vertices[:BODY_VERTEX_COUNT, 1])[::-1]
    y = skin_y[min(n_target, len(skin_y)) - 1]
    keep = np.zeros(base.n_vertices, dtype=bool)
    keep[:BODY_VERTEX_COUNT] = True
    keep &= base.vertices[:, 1] >= y
    mesh, _ = base.submesh(np.logical_and.reduceat(keep[base.corner_verts], base.loop_starts))
    mesh.groups = {}
    return mesh


def subdivide(mesh: PolyMesh) -> PolyMesh:
    """Split each n-gon into n quads (corner, edge midpoints, centre): positions stay on the old faces."""
    polys = mesh.polygons()
    V = mesh.vertices
    starts, totals = mesh.loop_starts, mesh.loop_totals
    nxt = np.arange(len(mesh.corner_verts)) + 1
    last = starts + totals - 1
    nxt[last] = starts
    a, b = mesh.corner_verts, mesh.corner_verts[nxt]
    edges, edge_of_corner = np.unique(np.sort(np.stack([a, b], 1), axis=1), axis=0, return_inverse=True)
    edge_of_corner = edge_of_corner.ravel()
    n, ne = len(V), len(edges)
    centres = np.array([V[p].mean(axis=0) for p in polys])
    verts = np.concatenate([V, V[edges].mean(axis=1), centres])
    prev = np.arange(len(a)) - 1
    prev[starts] = last
    poly_of_corner = np.repeat(np.arange(len(polys)), totals)
    quads = np.stack([a, n + edge_of_corner, n + ne + poly_of_corner, n + edge_of_corner[prev]], axis=1)
    return PolyMesh.from_polygons(verts, quads)
