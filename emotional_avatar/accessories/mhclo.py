"""MakeHuman ``.mhclo`` proxy fitting files: each proxy vertex as three base vertices, weights and an offset."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError

_AXES = {"x_scale": 0, "y_scale": 1, "z_scale": 2}
_SECTIONS = {"verts", "delete_verts", "weights", "vertexgroups", "vertex_groups"}


@dataclass
class MhcloFit:
    """The fit of a proxy (accessory) mesh to a base mesh, as MakeHuman stores it.

    ``refs (k, 3) int64`` base-vertex indices, ``weights (k, 3) float64`` barycentric weights and
    ``offsets (k, 3) float64`` per proxy vertex; ``scales`` maps an axis (0, 1, 2) to
    ``(v1, v2, reference_length)``: MakeHuman multiplies that offset component by
    ``|base[v1, axis] - base[v2, axis]| / reference_length`` so offsets grow with the body.
    """

    refs: np.ndarray
    weights: np.ndarray
    offsets: np.ndarray
    scales: dict[int, tuple[int, int, float]] = field(default_factory=dict)
    name: str = ""

    @property
    def n_vertices(self) -> int:
        return len(self.refs)

    def scale_factors(self, base_vertices: np.ndarray) -> np.ndarray:
        """Per-axis offset scale ``(3,)`` for the given base vertex positions."""
        factors = np.ones(3)
        for axis, (v1, v2, length) in self.scales.items():
            factors[axis] = abs(base_vertices[v1, axis] - base_vertices[v2, axis]) / length
        return factors

    def apply(self, base_vertices: np.ndarray) -> np.ndarray:
        """Proxy vertex positions ``(k, 3)`` fitted to ``base_vertices (n, 3)``."""
        base = np.asarray(base_vertices, dtype=np.float64)
        if self.refs.max() >= len(base):
            raise InvalidInputError(f"mhclo fit refers to base vertex {int(self.refs.max())}, "
                                    f"but the base mesh has {len(base)} vertices")
        points = np.einsum("kj,kjd->kd", self.weights, base[self.refs])
        return points + self.offsets * self.scale_factors(base)


def read_mhclo(path: str | os.PathLike) -> MhcloFit:
    """Read the fitting part of a ``.mhclo`` file (``verts 0`` block and ``*_scale`` lines).

    Single-index vertex lines (an exact copy of one base vertex) become weight (1, 0, 0), offset 0.
    Raises InvalidInputError for unreadable or malformed files.
    """
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as handle:
            lines = handle.read().splitlines()
    except OSError as exc:
        raise InvalidInputError(f"cannot read mhclo file {path}: {exc.strerror}") from None
    refs, weights, offsets, scales, name = [], [], [], {}, ""
    in_verts = False
    for number, line in enumerate(lines, 1):
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        try:
            if in_verts and parts[0][0].isdigit():
                _parse_vertex(parts, refs, weights, offsets)
                continue
            # Only section keywords end the vertex block; 'material', 'tag' etc. may sit inside it.
            if parts[0] in _SECTIONS:
                in_verts = parts[0] == "verts"
            elif parts[0] in _AXES:
                scales[_AXES[parts[0]]] = (int(parts[1]), int(parts[2]), float(parts[3]))
            elif parts[0] == "name":
                name = " ".join(parts[1:])
        except (ValueError, IndexError):
            raise InvalidInputError(f"{path}:{number}: malformed line in mhclo file") from None
    if not refs:
        raise InvalidInputError(f"{path}: no 'verts' block in mhclo file")
    return MhcloFit(np.asarray(refs, np.int64), np.asarray(weights), np.asarray(offsets), scales, name)


def _parse_vertex(parts, refs, weights, offsets) -> None:
    if len(parts) == 1:
        refs.append([int(parts[0])] * 3)
        weights.append([1.0, 0.0, 0.0])
        offsets.append([0.0, 0.0, 0.0])
    elif len(parts) == 9:
        refs.append([int(p) for p in parts[:3]])
        weights.append([float(p) for p in parts[3:6]])
        offsets.append([float(p) for p in parts[6:9]])
    else:
        raise ValueError(parts)
