"""Test helper: the MakeHuman head-and-neck cut of base.obj (as the default avatar cuts it) and its face units."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from emotional_avatar.mesh import read_obj, read_target

BODY_VERTEX_COUNT = 13380     # hm08 skin; the rest is helper geometry
NECK_BASE_Y = 5.75


@lru_cache(maxsize=None)
def _load(base_path: str):
    base = read_obj(base_path)
    keep = np.zeros(base.n_vertices, dtype=bool)
    keep[:BODY_VERTEX_COUNT] = True
    keep &= base.vertices[:, 1] >= NECK_BASE_Y
    mask = np.logical_and.reduceat(keep[base.corner_verts], base.loop_starts)
    head, base_index = base.submesh(mask)
    head.groups = {}
    return base, head, base_index


def head_cut(makehuman_dir):
    """``(base PolyMesh, head PolyMesh, base_index (n,))``; head vertices keep base.obj coordinates."""
    base, head, base_index = _load(str(makehuman_dir / "base" / "base.obj"))
    return base, head.submesh(np.ones(head.n_polygons, bool))[0], base_index.copy()


def face_unit(makehuman_dir, name: str, n_vertices: int) -> np.ndarray:
    """ARKit face unit ``name`` as a dense ``(n_vertices, 3)`` displacement on base.obj."""
    idx, delta = read_target(makehuman_dir / "base" / "faceunits_arkit" / f"{name}.target")
    out = np.zeros((n_vertices, 3))
    out[idx] = delta
    return out
