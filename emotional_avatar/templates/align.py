"""Warp a template into an avatar's UV layout: its feature points land on the UVs of the matching handles.

The warp is a thin-plate spline (scipy's RBFInterpolator) from the avatar's UV pixels back to the
template's pixels, evaluated on a coarse grid and upsampled (the spline is smooth), then applied with
``cv2.remap`` on premultiplied colour (no dark fringes at the paint's edges). The output covers only the
face's UV box (the handles' box plus a margin) — the shader maps that box back onto the UVs — so a 1024 px texture spends its
pixels on the face; paint is masked to the face island, so other islands sharing the box stay clean.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError
from ..handles.layout import HANDLE_LANDMARKS
from ..mesh import PolyMesh
from .template import Template
from .uv import handle_uvs, island_triangles_uv

GRID_STEP = 8              # px between exact spline evaluations
MASK_DILATE = 3            # px the island mask grows by (texture filtering across the seam)


@dataclass
class AlignedTemplate:
    """``image`` (h, w, 4) uint8 straight-alpha RGBA covering ``uv_box`` (u0, v0, u1, v1) of the UV map.

    Row 0 of ``image`` is the top (v = v1), as in a PNG file; ``points`` are the handles' pixels in it.
    """

    name: str
    emotion: str | None
    image: np.ndarray
    uv_box: tuple[float, float, float, float]
    points: dict[int, np.ndarray]
    report: dict = field(default_factory=dict)

    def uv_to_pixel(self, uv: np.ndarray) -> np.ndarray:
        """(k, 2) UVs -> (k, 2) (x, y) pixel coordinates in ``image`` (continuous, 0 = left/top edge)."""
        u0, v0, u1, v1 = self.uv_box
        h, w = self.image.shape[:2]
        uv = np.asarray(uv, np.float64)
        return np.stack([(uv[:, 0] - u0) / (u1 - u0) * w, (v1 - uv[:, 1]) / (v1 - v0) * h], axis=1)

    def sample(self, uv: np.ndarray) -> np.ndarray:
        """Bilinear RGBA (k, 4) float in 0..1 at UVs (k, 2) (outside the box: transparent)."""
        import cv2

        xy = self.uv_to_pixel(uv).astype(np.float32) - 0.5
        img = self.image.astype(np.float32) / 255.0
        out = cv2.remap(img, xy[:, :1], xy[:, 1:], cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        return out.reshape(-1, 4)

    def as_template(self) -> Template:
        """This aligned texture as a template in its own right (its points are the handle pixels)."""
        return Template(self.name, self.image, dict(self.points), self.emotion)


def _tps(src: np.ndarray, dst: np.ndarray, smoothing: float = 0.0):
    from scipy.interpolate import RBFInterpolator

    return RBFInterpolator(src, dst, kernel="thin_plate_spline", smoothing=smoothing, degree=1)


def holdout_error(template_px: np.ndarray, uv_px: np.ndarray) -> np.ndarray:
    """Leave-one-out error (k,) in output px: how far each feature lands when the warp is fit without it."""
    errors = np.empty(len(uv_px))
    for i in range(len(uv_px)):
        keep = np.arange(len(uv_px)) != i
        errors[i] = np.linalg.norm(_tps(template_px[keep], uv_px[keep])(template_px[i:i + 1])[0] - uv_px[i])
    return errors


def align_template(template: Template, mesh: PolyMesh, handle_vertices, size: int = 1024,
                   margin: float = 0.3, holdout: bool = False) -> AlignedTemplate:
    """Warp ``template`` onto ``mesh``'s UV map at its handles (100 vertices in HANDLE_LANDMARKS order).

    Parameters
    ----------
    template : the template (image + landmark pixels).
    mesh : PolyMesh with ``corner_uvs``.
    handle_vertices : (100,) int64 vertex index of each handle landmark.
    size : pixels along the longer side of the face island's UV box.
    margin : border around the handles' UV box, as a fraction of its size (paint outside it is cut off;
        the box never leaves the face island's own box).
    holdout : also compute the leave-one-out landing error of the feature points (report["holdout_px"]).
    """
    import cv2

    t0 = time.perf_counter()
    handle_vertices = np.asarray(handle_vertices, dtype=np.int64)
    if len(handle_vertices) != len(HANDLE_LANDMARKS):
        raise InvalidInputError(f"expected {len(HANDLE_LANDMARKS)} handle vertices, got {len(handle_vertices)}")
    handles = handle_uvs(mesh, handle_vertices)
    index_of = {int(lm): k for k, lm in enumerate(HANDLE_LANDMARKS)}
    landmarks = [int(lm) for lm in template.landmarks if handles.on_island[index_of[int(lm)]]]
    if len(landmarks) < 6:
        raise InvalidInputError(f"only {len(landmarks)} of the template's feature points lie on the face's UV island: "
                                "the face must be unwrapped as one island")
    uv = handles.uv[[index_of[lm] for lm in landmarks]]
    src = template.pixels(landmarks)

    triangles = island_triangles_uv(mesh, handles.islands, handles.island)
    on = handles.uv[handles.on_island]
    pad = margin * np.ptp(on, axis=0)
    corners = triangles.reshape(-1, 2)
    low = np.maximum(on.min(0) - pad, corners.min(0))
    high = np.minimum(on.max(0) + pad, corners.max(0))
    extent = high - low
    w, h = (size, max(16, int(round(size * extent[1] / extent[0])))) if extent[0] >= extent[1] else \
        (max(16, int(round(size * extent[0] / extent[1]))), size)
    aligned = AlignedTemplate(template.name, template.emotion, np.zeros((h, w, 4), np.uint8),
                              (float(low[0]), float(low[1]), float(high[0]), float(high[1])), {})
    dst = aligned.uv_to_pixel(uv)
    aligned.points = {lm: p for lm, p in zip(landmarks, dst)}

    # inverse warp: output pixel -> template pixel, exact on a coarse grid, bilinear in between
    inverse = _tps(dst, src)
    gx = np.arange(0, w + GRID_STEP, GRID_STEP, dtype=np.float64)
    gy = np.arange(0, h + GRID_STEP, GRID_STEP, dtype=np.float64)
    grid = np.stack(np.meshgrid(gx, gy), axis=-1).reshape(-1, 2)
    coarse = inverse(grid).reshape(len(gy), len(gx), 2).astype(np.float32)
    centres = np.stack(np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5), axis=-1).astype(np.float32) / GRID_STEP
    maps = cv2.remap(coarse, centres[..., 0], centres[..., 1], cv2.INTER_LINEAR)   # (h, w, 2) template px
    image = template.image.astype(np.float32) / 255.0
    image[..., :3] *= image[..., 3:]
    warped = cv2.remap(image, maps[..., 0] - 0.5, maps[..., 1] - 0.5, cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0, 0))

    mask = np.zeros((h, w), np.uint8)
    polys = np.round(aligned.uv_to_pixel(triangles.reshape(-1, 2)).reshape(-1, 3, 2) * 4).astype(np.int32)
    cv2.fillPoly(mask, list(polys), 255, lineType=cv2.LINE_8, shift=2)
    if MASK_DILATE:
        mask = cv2.dilate(mask, np.ones((2 * MASK_DILATE + 1,) * 2, np.uint8))
    alpha = warped[..., 3] * (mask > 0)
    rgb = np.where(alpha[..., None] > 1e-4, warped[..., :3] / np.maximum(warped[..., 3:], 1e-4), 0.0)
    aligned.image = np.round(np.clip(np.concatenate([rgb, alpha[..., None]], axis=2), 0, 1) * 255).astype(np.uint8)

    # where the feature points actually land: template px the final map gives at each handle's pixel,
    # converted to output px by the local scale of the warp
    at = cv2.remap(maps, dst[:, :1].astype(np.float32) - 0.5, dst[:, 1:].astype(np.float32) - 0.5,
                   cv2.INTER_LINEAR).reshape(-1, 2)
    scale = np.sqrt(np.abs(np.linalg.det(np.cov(src.T))) / max(np.abs(np.linalg.det(np.cov(dst.T))), 1e-12)) ** 0.5
    aligned.report = {"points_used": len(landmarks), "points_template": len(template.points),
                      "handles_off_island": int((~handles.on_island).sum()),
                      "handles_on_several_islands": int(handles.multi_island.sum()),
                      "size": (w, h), "feature_error_px": float(np.abs(at - src).max() / scale),
                      "seconds": time.perf_counter() - t0}
    if holdout:
        errors = holdout_error(src, dst)
        aligned.report.update(holdout_px_mean=float(errors.mean()), holdout_px_max=float(errors.max()))
    return aligned
