"""Warp a template into an avatar's UV layout: its feature points land on the UVs of the matching handles.

The warp goes through the surface, so UV seams, islands and the unwrap's distortion do not bend the
paint: (1) a frontal frame of the face from its handles (eye line, eyes-to-mouth) projects every vertex to
2D; (2) a thin-plate spline (scipy's RBFInterpolator) maps the handles' frontal positions to the template's
feature points, and so gives every vertex its template pixel; (3) the front-facing triangles are
rasterised in UV space with those template pixels interpolated barycentrically, which is the texel ->
template lookup ``cv2.remap`` applies (on premultiplied colour, so paint edges have no dark fringes).
The output covers only the face's UV box (the handles' box on the face island plus a margin); the
shader maps that box back onto the UVs, so a 1024 px texture spends its pixels on the face.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError
from ..handles.layout import HANDLE_LANDMARKS, HANDLE_PARTS
from ..mesh import PolyMesh
from .template import Template
from .uv import handle_uvs, uv_islands

MASK_DILATE = 3            # px the painted texels grow by (texture filtering across seams)
MIN_FACING = 0.05          # cosine between a painted triangle's normal and the face's forward axis
FRONT_DEPTH = 0.35         # triangles deeper than this x face height behind the face oval get no paint
FEATURE_FACING = 0.25      # a feature point's skin faces the canonical view at least this squarely ...
STAND_IN_REACH = 0.03      # ... else it steers from the visible vertex within this x face height (frontally)


@dataclass
class AlignedTemplate:
    """``image`` (h, w, 4) uint8 straight-alpha RGBA covering ``uv_box`` (u0, v0, u1, v1) of the UV map.

    Row 0 of ``image`` is the top (v = v1), as in a PNG file; ``points`` are the handles' pixels in it
    (a stand-in's where the handle's own skin turns away from the view, see :func:`stand_ins`).
    """

    name: str
    emotion: str | None
    image: np.ndarray
    uv_box: tuple[float, float, float, float]
    points: dict[int, np.ndarray]
    report: dict = field(default_factory=dict)
    edge_on: frozenset = frozenset()     # handle landmarks whose texel lies on skin seen edge-on
    folded: frozenset = frozenset()      # ... whose handle vertex does not face the view (edge-on or turned in)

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
        """This aligned texture as a template in its own right (its points are the handle pixels).

        The pixels of handles whose own skin turns away from the view (``folded``: the inner side of a
        lid's rim, the face oval seen edge-on) are left out, stand-in or not: the unwrap folds at the lid's
        rim and, on the silhouette, its coordinates run ~1/cos(view angle) times faster than the frontal
        position, so a spline through them overshoots between the points. Measured on the default head,
        kumadori drawn on MakeHuman's unwrap -> the cylindrical one, IoU of the painted face vertices:
        0.52 with all 100 handle pixels, 0.70 with stand-ins, 0.82 with the folded ones left out."""
        points = {lm: p for lm, p in self.points.items() if lm not in self.folded}
        return Template(self.name, self.image, points if len(points) >= 6 else dict(self.points), self.emotion)


def _tps(src: np.ndarray, dst: np.ndarray, smoothing: float = 0.0):
    from scipy.interpolate import RBFInterpolator

    return RBFInterpolator(src, dst, kernel="thin_plate_spline", smoothing=smoothing, degree=1)


def face_frame(handle_positions: np.ndarray) -> np.ndarray:
    """(3, 3) rows x (towards the face's left), y (up), z (out of the face) from the 100 handle positions."""
    part = {}
    start = 0
    for name, ids in HANDLE_PARTS.items():
        part[name] = handle_positions[start:start + len(ids)].mean(axis=0)
        start += len(ids)
    x = part["left_eye"] - part["right_eye"]
    x /= np.linalg.norm(x)
    up = (part["left_eye"] + part["right_eye"]) / 2 - part["outer_lips"]
    up -= x * (up @ x)
    up /= np.linalg.norm(up)
    return np.stack([x, up, np.cross(x, up)])


def holdout_error(frontal: np.ndarray, template_px: np.ndarray) -> np.ndarray:
    """Leave-one-out error (k,) in template px: where each feature lands when the warp is fit without it."""
    errors = np.empty(len(frontal))
    for i in range(len(frontal)):
        keep = np.arange(len(frontal)) != i
        errors[i] = np.linalg.norm(_tps(frontal[keep], template_px[keep])(frontal[i:i + 1])[0] - template_px[i])
    return errors


def _triangles(mesh: PolyMesh) -> tuple[np.ndarray, np.ndarray]:
    """Fan triangles as corner indices (m, 3) and their polygon (m,)."""
    poly = np.repeat(np.arange(mesh.n_polygons), mesh.loop_totals - 2)
    first = np.concatenate([[0], np.cumsum(mesh.loop_totals - 2)[:-1]])
    k = np.arange(len(poly)) - first[poly]
    base = mesh.loop_starts[poly]
    return np.stack([base, base + k + 1, base + k + 2], axis=1), poly


def _vertex_facing(mesh: PolyMesh, tri_verts: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(n_vertices,) cosine between each vertex's (area-weighted) normal and the face's forward axis."""
    summed = np.zeros((mesh.n_vertices, 3))
    for j in range(3):
        np.add.at(summed, tri_verts[:, j], normal)
    return summed[:, 2] / np.maximum(np.linalg.norm(summed, axis=1), 1e-12)


def stand_ins(handle_vertices: np.ndarray, local: np.ndarray, vertex_facing: np.ndarray, face_height: float,
              usable: np.ndarray | None = None) -> np.ndarray:
    """(100,) vertex each feature point is pinned to: the handle itself where its skin faces the canonical
    view (``FEATURE_FACING``), else the visible vertex nearest to it in the frontal view, no further than
    ``STAND_IN_REACH`` face heights and not behind it (and ``usable``: on the face's UV island).

    Handles found by raycasting a face render sit where the landmark is seen from the front, but on a
    lid's rim the ray can end on the inner side that turns in under the lid in front (facing away), and
    on the face oval on skin seen edge-on. Their frontal position is right, their texel is not a place
    paint reaches: the paint there is cut by the silhouette, or hidden, and the unwrap folds or stretches
    around it (a UV-space drawing steered by such a texel bends). The visible skin next to it is at
    nearly the same frontal position, so the warp keeps its shape and the feature lands where it shows.
    Where no visible skin is that near (the face oval's silhouette on a round head) the handle stays:
    moving it would pull the oval inwards (``AlignedTemplate.edge_on``).
    """
    from scipy.spatial import cKDTree

    out = handle_vertices.copy()
    hidden = np.flatnonzero(vertex_facing[handle_vertices] < FEATURE_FACING)
    if not len(hidden):
        return out
    visible = np.flatnonzero((vertex_facing >= FEATURE_FACING) & (True if usable is None else usable))
    tree = cKDTree(local[visible, :2])
    reach = STAND_IN_REACH * face_height
    for k in hidden:
        v = handle_vertices[k]
        near = visible[tree.query_ball_point(local[v, :2], reach)]
        near = near[(local[near, 2] > local[v, 2] - 0.01 * face_height)
                    & (np.linalg.norm(local[near] - local[v], axis=1) < 5 * reach)]
        near = near[~np.isin(near, out)]           # two features on one vertex would tear the spline
        if len(near):
            out[k] = near[np.argmin(np.linalg.norm(local[near, :2] - local[v, :2], axis=1))]
    return out


def _rasterise(tri_px: np.ndarray, tri_values: np.ndarray, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """Barycentric interpolation of per-corner values (m, 3, 2) over triangles (m, 3, 2) px: (h, w, 2), mask."""
    import cv2

    ids = np.zeros((h, w), np.int32)
    pts = np.round(tri_px * 16).astype(np.int32)
    for t in range(len(pts)):
        cv2.fillConvexPoly(ids, pts[t], t + 1, lineType=cv2.LINE_8, shift=4)
    ys, xs = np.nonzero(ids)
    tri = ids[ys, xs] - 1
    p = np.stack([xs + 0.5, ys + 0.5], axis=1)
    a, b, c = tri_px[tri, 0], tri_px[tri, 1], tri_px[tri, 2]
    v0, v1, v2 = b - a, c - a, p - a
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    den = np.where(np.abs(den) < 1e-12, 1e-12, den)
    wb = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
    wc = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
    wb, wc = np.clip(wb, 0, 1), np.clip(wc, 0, 1)
    scale = np.maximum(wb + wc, 1.0)
    wb, wc = wb / scale, wc / scale
    wa = 1 - wb - wc
    values = tri_values[tri]
    out = np.zeros((h, w, 2), np.float32)
    out[ys, xs] = wa[:, None] * values[:, 0] + wb[:, None] * values[:, 1] + wc[:, None] * values[:, 2]
    return out, ids > 0


def align_template(template: Template, mesh: PolyMesh, handle_vertices, size: int = 1024,
                   margin: float = 0.3, holdout: bool = False) -> AlignedTemplate:
    """Warp ``template`` onto ``mesh``'s UV map at its handles (100 vertices in HANDLE_LANDMARKS order).

    Parameters
    ----------
    template : the template (image + landmark pixels).
    mesh : PolyMesh with ``corner_uvs``.
    handle_vertices : (100,) int64 vertex index of each handle landmark.
    size : pixels along the longer side of the face's UV box.
    margin : border around the handles' UV box, as a fraction of its size (paint outside it is cut off).
    holdout : also compute the leave-one-out landing error of the feature points (report["holdout_px_*"]).
    """
    import cv2
    from scipy.ndimage import distance_transform_edt

    t0 = time.perf_counter()
    handle_vertices = np.asarray(handle_vertices, dtype=np.int64)
    if len(handle_vertices) != len(HANDLE_LANDMARKS):
        raise InvalidInputError(f"expected {len(HANDLE_LANDMARKS)} handle vertices, got {len(handle_vertices)}")
    index_of = {int(lm): k for k, lm in enumerate(HANDLE_LANDMARKS)}
    landmarks = [int(lm) for lm in template.landmarks]
    src = template.pixels(landmarks)

    # the face's frontal frame, and how squarely each triangle (and vertex) faces the canonical view
    positions = mesh.vertices[handle_vertices]
    frame = face_frame(positions)
    centre = positions.mean(axis=0)
    local = (mesh.vertices - centre) @ frame.T
    frontal = local[:, :2] * [1.0, -1.0]                          # image convention: y down
    corners, poly_of_tri = _triangles(mesh)
    tri_verts = mesh.corner_verts[corners]
    face_height = np.ptp(local[handle_vertices, 1])
    front = (local[tri_verts, 2] > local[handle_vertices, 2].min() - FRONT_DEPTH * face_height).all(axis=1)
    p0, p1, p2 = local[tri_verts[:, 0]], local[tri_verts[:, 1]], local[tri_verts[:, 2]]
    normal = np.cross(p1 - p0, p2 - p0)
    facing = normal[:, 2] / np.maximum(np.linalg.norm(normal, axis=1), 1e-12)
    winding = np.sign(np.median(facing[front])) or 1.0              # either winding
    facing, normal = facing * winding, normal * winding
    vertex_facing = _vertex_facing(mesh, tri_verts, normal)

    # feature points on skin the canonical view sees: a handle on the inner side of the eyelid's rim (it
    # turns in under the lid in front; the default head's upper and lower lids' middle points, facing
    # -0.97 / -0.83) has its texel where no paint lands and the unwrap folds, so its feature steers from
    # the visible skin next to it (a stand-in, ~0.005 face heights away in the frontal view)
    islands = uv_islands(mesh)
    face_island = handle_uvs(mesh, handle_vertices, islands).island
    on_face = np.zeros(mesh.n_vertices, bool)
    on_face[mesh.corner_verts[np.repeat(islands, mesh.loop_totals) == face_island]] = True
    features = stand_ins(handle_vertices, local, vertex_facing, face_height, usable=on_face)
    handles = handle_uvs(mesh, features, islands)
    used = np.array([index_of[lm] for lm in landmarks])
    vertex_px = _tps(frontal[features[used]], src)(frontal)

    # the face's UV box: the handles on the face island, plus a margin
    on = handles.uv[handles.on_island]
    pad = margin * np.ptp(on, axis=0)
    low, high = on.min(0) - pad, on.max(0) + pad
    extent = high - low
    w, h = (size, max(16, int(round(size * extent[1] / extent[0])))) if extent[0] >= extent[1] else \
        (max(16, int(round(size * extent[0] / extent[1]))), size)
    aligned = AlignedTemplate(template.name, template.emotion, np.zeros((h, w, 4), np.uint8),
                              (float(low[0]), float(low[1]), float(high[0]), float(high[1])), {})
    aligned.points = {int(lm): p for lm, p, ok in zip(HANDLE_LANDMARKS, aligned.uv_to_pixel(handles.uv),
                                                      handles.on_island) if ok}
    aligned.edge_on = frozenset(int(lm) for lm, f in zip(HANDLE_LANDMARKS, vertex_facing[features])
                                if f < FEATURE_FACING)
    aligned.folded = frozenset(int(lm) for lm, f in zip(HANDLE_LANDMARKS, vertex_facing[handle_vertices])
                               if f < FEATURE_FACING)

    # front-facing triangles whose UVs reach into the box; facing the front: surfaces under the chin or
    # the nose share the frontal position of the skin in front of them and must not take its paint
    front &= facing > MIN_FACING
    tri_px = aligned.uv_to_pixel(mesh.corner_uvs[corners].reshape(-1, 2)).reshape(-1, 3, 2)
    inside = (tri_px.max(axis=1) >= 0).all(axis=1) & (tri_px.min(axis=1) <= [w, h]).all(axis=1)
    keep = np.flatnonzero(front & inside)
    # where triangles overlap in UV (folds of a projected unwrap, other islands in the box), the face
    # island wins, then the surface nearest the viewer: painter's order, drawn back to front
    on_face = handles.islands[poly_of_tri[keep]] == handles.island
    keep = keep[np.lexsort((local[tri_verts[keep], 2].mean(axis=1), on_face))]
    maps, covered = _rasterise(tri_px[keep], vertex_px[tri_verts[keep]].astype(np.float32), w, h)
    if MASK_DILATE:                                    # texels just outside the triangles copy their nearest
        distance, (iy, ix) = distance_transform_edt(~covered, return_indices=True)
        grow = (distance <= MASK_DILATE) & ~covered
        maps[grow] = maps[iy[grow], ix[grow]]
        covered = covered | grow

    image = template.image.astype(np.float32) / 255.0
    image[..., :3] *= image[..., 3:]
    warped = cv2.remap(image, maps[..., 0] - 0.5, maps[..., 1] - 0.5, cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0, 0))
    alpha = warped[..., 3] * covered
    rgb = np.where(alpha[..., None] > 1e-4, warped[..., :3] / np.maximum(warped[..., 3:], 1e-4), 0.0)
    aligned.image = np.round(np.clip(np.concatenate([rgb, alpha[..., None]], axis=2), 0, 1) * 255).astype(np.uint8)

    # where the feature points land: the template pixel the texel of each handle (face island) looks up
    px_per_template = np.sqrt(np.abs(np.linalg.det(np.cov(np.array(list(aligned.points.values())).T)))
                              / max(np.abs(np.linalg.det(np.cov(src.T))), 1e-12)) ** 0.5
    errors = []
    for lm, p in aligned.points.items():
        if lm in template.points:
            x, y = np.clip(p.astype(int), 0, [w - 1, h - 1])
            if covered[y, x]:
                errors.append(np.linalg.norm(maps[y, x] - template.points[lm]))
    aligned.report = {"points_used": len(landmarks), "points_on_face_island": len(aligned.points),
                      "handles_on_several_islands": int(handles.multi_island.sum()),
                      "stand_ins": int((features != handle_vertices).sum()),
                      # feature points left on skin seen edge-on (the face oval's silhouette): paint round
                      # them is cut where the surface turns away
                      "edge_on": [lm for lm in landmarks if lm in aligned.edge_on],
                      "size": (w, h), "triangles": len(keep),
                      "feature_error_px": float(np.median(errors) * px_per_template) if errors else float("nan"),
                      "feature_error_px_max": float(np.max(errors) * px_per_template) if errors else float("nan"),
                      "seconds": time.perf_counter() - t0}
    if holdout:
        loo = holdout_error(frontal[features[used]], src) * px_per_template
        aligned.report.update(holdout_px_mean=float(loo.mean()), holdout_px_max=float(loo.max()))
    return aligned


def template_from_texture(image: np.ndarray, mesh: PolyMesh, handle_vertices, name: str = "painted",
                          uv_box=(0.0, 0.0, 1.0, 1.0), emotion: str | None = None) -> Template:
    """Turn paint made in one mesh's UV space into a portable template on the canonical face.

    The inverse of :func:`align_template`: every canonical pixel finds the point of ``mesh``'s face in front
    of it (same frontal frame and spline, from the handles to the canonical landmarks) and takes the paint
    at that point's UV. The template then aligns to any other mesh like a built-in one.

    Parameters
    ----------
    image : (h, w, 4) uint8 RGBA texture whose row 0 is the top (v = uv_box's v1), straight alpha.
    mesh, handle_vertices : the mesh it was painted on and its 100 handle vertices.
    uv_box : (u0, v0, u1, v1) part of the UV map the image covers (the whole map by default).
    """
    import cv2

    from .canonical import CANVAS, canonical_points

    handle_vertices = np.asarray(handle_vertices, dtype=np.int64)
    if mesh.corner_uvs is None:
        raise InvalidInputError("the mesh has no UV map: unwrap it (or add a UV map) first")
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 4 or image.dtype != np.uint8:
        raise InvalidInputError(f"the painted texture must be 8-bit RGBA, got {image.dtype} {image.shape}")
    points = canonical_points()
    target = np.array([points[int(lm)] for lm in HANDLE_LANDMARKS])
    positions = mesh.vertices[handle_vertices]
    frame = face_frame(positions)
    local = (mesh.vertices - positions.mean(axis=0)) @ frame.T
    frontal = local[:, :2] * [1.0, -1.0]
    vertex_px = _tps(frontal[handle_vertices], target)(frontal)
    corners, _ = _triangles(mesh)
    tri_verts = mesh.corner_verts[corners]
    face_height = np.ptp(local[handle_vertices, 1])
    p0, p1, p2 = local[tri_verts[:, 0]], local[tri_verts[:, 1]], local[tri_verts[:, 2]]
    normal = np.cross(p1 - p0, p2 - p0)
    facing = normal[:, 2] / np.maximum(np.linalg.norm(normal, axis=1), 1e-12)
    front = (local[tri_verts, 2] > local[handle_vertices, 2].min() - FRONT_DEPTH * face_height).all(axis=1)
    facing *= np.sign(np.median(facing[front])) or 1.0
    keep = np.flatnonzero(front & (facing > MIN_FACING))
    keep = keep[np.argsort(local[tri_verts[keep], 2].mean(axis=1))]       # nearest surface drawn last
    h, w = image.shape[:2]
    u0, v0, u1, v1 = uv_box
    uv = mesh.corner_uvs[corners[keep]]
    texel = np.stack([(uv[..., 0] - u0) / (u1 - u0) * w, (v1 - uv[..., 1]) / (v1 - v0) * h], axis=-1)
    maps, covered = _rasterise(vertex_px[tri_verts[keep]], texel.astype(np.float32), CANVAS, CANVAS)
    colour = image.astype(np.float32) / 255.0
    colour[..., :3] *= colour[..., 3:]
    warped = cv2.remap(colour, maps[..., 0] - 0.5, maps[..., 1] - 0.5, cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0, 0))
    alpha = warped[..., 3] * covered
    rgb = np.where(alpha[..., None] > 1e-4, warped[..., :3] / np.maximum(warped[..., 3:], 1e-4), 0.0)
    out = np.round(np.clip(np.concatenate([rgb, alpha[..., None]], axis=2), 0, 1) * 255).astype(np.uint8)
    if not out[..., 3].any():
        raise InvalidInputError("the texture has no paint on the face")
    return Template(name, out, {int(lm): points[int(lm)] for lm in HANDLE_LANDMARKS}, emotion)
