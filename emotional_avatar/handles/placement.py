"""Render-detect-raycast: landmarks found on a render of the avatar become its handle vertices."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import AvatarError
from ..geometry.rays import nearest_hits
from .pinhole import PinholeCamera
from .layout import HANDLE_LANDMARKS
from .refine import choose_vertices, refine_handles

#: refuse the placement when more handle rays than this miss the mesh (the face was not really found)
MAX_MISS_FRACTION = 0.1
#: vertices considered when snapping a hit point (the nearest unused one wins)
SNAP_CANDIDATES = 8


@dataclass(frozen=True)
class HandlePlacement:
    """Where the handle landmarks landed on a mesh (all arrays in HANDLE_LANDMARKS order).

    vertices    : (100,) unique vertex index of each handle.
    hit_points  : (100, 3) surface point the landmark's ray hit (or the closest point to the ray on a miss).
    snap_error  : (100,) distance from the hit point to the chosen vertex, in mesh units (large where a
                  lip handle was moved off the mouth's inside onto its lip).
    missed      : (100,) bool, True where the ray missed the mesh.
    corrections : what ``refine.refine_handles`` found (a mouth opening, mirror symmetry).
    """

    vertices: np.ndarray
    hit_points: np.ndarray
    snap_error: np.ndarray
    missed: np.ndarray
    corrections: dict = field(default_factory=dict)

    @property
    def landmarks(self) -> np.ndarray:
        return HANDLE_LANDMARKS


def place_handles(landmarks_px: np.ndarray, camera: PinholeCamera, vertices: np.ndarray,
                  triangles: np.ndarray) -> HandlePlacement:
    """Cast the handle landmarks (468 x >=2 image pixels of a render) onto the mesh.

    ``camera`` must be the render's camera expressed in the mesh's own frame. The hits are corrected by
    the mesh (``refine.py``: lip handles on their own lip, mirrored pairs on a symmetric mesh) and snap
    to distinct vertices, nearest first.
    """
    landmarks_px = np.asarray(landmarks_px, dtype=np.float64)
    if landmarks_px.ndim != 2 or landmarks_px.shape[0] != 468:
        raise AvatarError(f"expected 468 FaceMesh landmarks, got shape {landmarks_px.shape}")
    origins, directions = camera.rays(landmarks_px[HANDLE_LANDMARKS, :2])
    tri, _, bary = nearest_hits(origins, directions, vertices, triangles)
    missed = tri < 0
    if missed.mean() > MAX_MISS_FRACTION:
        raise AvatarError(f"{missed.sum()} of {len(missed)} handle rays missed the mesh: the face was "
                          "not found on it (is the face towards the camera?)")
    hits = np.einsum("rk,rkj->rj", bary, vertices[triangles[np.maximum(tri, 0)]])
    hits[missed] = _closest_to_rays(origins[missed], directions[missed], vertices)
    chosen, corrections = refine_handles(hits, vertices, triangles, origins, directions)
    return HandlePlacement(chosen, hits, np.linalg.norm(vertices[chosen] - hits, axis=1), missed, corrections)


def _closest_to_rays(origins: np.ndarray, directions: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """For rays that missed (e.g. through an eye opening): the vertex nearest each ray line."""
    out = np.empty((len(origins), 3))
    for k, (o, d) in enumerate(zip(origins, directions)):
        rel = vertices - o
        along = rel @ d
        dist = np.linalg.norm(rel - along[:, None] * d, axis=1) + 1e-3 * np.maximum(along, 0)
        out[k] = vertices[np.argmin(np.where(along > 0, dist, np.inf))]
    return out


def snap_unique(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Nearest vertex to each point, no vertex used twice (closest claims first).

    Also the manual correction path: handle markers the user moved are re-snapped with it.
    """
    return choose_vertices(np.asarray(points, dtype=np.float64), vertices, {}, candidates=SNAP_CANDIDATES)
