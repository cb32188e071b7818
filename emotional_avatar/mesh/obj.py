"""Wavefront OBJ reading and writing (positions, per-corner UVs, groups), vectorised."""

from __future__ import annotations

import os

import numpy as np

from ..errors import InvalidInputError
from ..files import write_text
from .polymesh import PolyMesh


def read_obj(path: str | os.PathLike) -> PolyMesh:
    """Read an OBJ file into a PolyMesh. ``g``/``o`` names become polygon groups.

    Raises InvalidInputError with the file name and line for malformed files.
    """
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as handle:
            lines = handle.read().splitlines()
    except OSError as exc:
        raise InvalidInputError(f"cannot read OBJ file {path}: {exc.strerror}") from None

    positions, texcoords, polygons, poly_uv = [], [], [], []
    groups: dict[str, list[int]] = {}
    current_group = None
    for number, line in enumerate(lines, 1):
        parts = line.split()
        if not parts:
            continue
        tag = parts[0]
        try:
            if tag == "v":
                positions.append([float(x) for x in parts[1:4]])
            elif tag == "vt":
                texcoords.append([float(x) for x in parts[1:3]])
            elif tag == "f":
                corners = [c.split("/") for c in parts[1:]]
                polygons.append([_resolve(int(c[0]), len(positions)) for c in corners])
                has_uv = all(len(c) > 1 and c[1] for c in corners)
                poly_uv.append([_resolve(int(c[1]), len(texcoords)) for c in corners] if has_uv else None)
                if current_group is not None:
                    groups.setdefault(current_group, []).append(len(polygons) - 1)
            elif tag in ("g", "o"):
                current_group = " ".join(parts[1:]) or None
        except (ValueError, IndexError):
            raise InvalidInputError(f"{path}:{number}: malformed '{tag}' line") from None

    if not positions:
        raise InvalidInputError(f"{path}: no vertices")
    if not polygons:
        raise InvalidInputError(f"{path}: no faces")
    corner_uvs = None
    if texcoords and all(uv is not None for uv in poly_uv):
        uv_index = np.concatenate([np.asarray(u) for u in poly_uv])
        corner_uvs = np.asarray(texcoords, dtype=np.float64)[uv_index]
    group_arrays = {k: np.asarray(v, dtype=np.int64) for k, v in groups.items()}
    try:
        return PolyMesh.from_polygons(np.asarray(positions, dtype=np.float64), polygons,
                                      corner_uvs, group_arrays)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{path}: {exc}") from None


def _resolve(index: int, count: int) -> int:
    """OBJ indices are 1-based; negative ones count back from the latest element."""
    resolved = index - 1 if index > 0 else count + index
    if not 0 <= resolved < count:
        raise IndexError(index)
    return resolved


def write_obj(path: str | os.PathLike, mesh: PolyMesh, vertices: np.ndarray | None = None, inputs=()) -> None:
    """Write ``mesh`` (optionally with other vertex positions of the same count) as OBJ, atomically
    (``files.write_text``; never over one of ``inputs``)."""
    verts = mesh.vertices if vertices is None else np.asarray(vertices)
    if verts.shape != mesh.vertices.shape:
        raise InvalidInputError("vertex positions do not match the mesh")
    out = ["# written by Emotional Avatar"]
    out += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    if mesh.corner_uvs is not None:
        out += [f"vt {u:.6f} {v:.6f}" for u, v in mesh.corner_uvs]
    corner = 0
    for poly in mesh.polygons():
        if mesh.corner_uvs is not None:
            items = [f"{v + 1}/{corner + i + 1}" for i, v in enumerate(poly)]
        else:
            items = [str(v + 1) for v in poly]
        corner += len(poly)
        out.append("f " + " ".join(items))
    write_text(path, "\n".join(out) + "\n", inputs, "OBJ")
