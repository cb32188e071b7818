"""Registering an accessory on a face (Cho et al. 2015, Sec. 3): similarity transform, then linear deformation."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from ..deform import DeformationBasis, mesh_triangles
from ..errors import InvalidInputError
from ..mesh import PolyMesh
from .binding import Binding, bind
from .closest import Surface
from .feature_points import choose_ld_points
from .similarity import Similarity, umeyama

log = logging.getLogger(__name__)


@dataclass
class Registration:
    """An accessory fitted to a face, with what is needed to make it follow the face."""

    similarity: Similarity
    aligned: np.ndarray          # (n, 3) accessory vertices after the similarity transform
    vertices: np.ndarray         # (n, 3) after the LD deformation: the fitted accessory
    binding: Binding
    basis: DeformationBasis      # the accessory's own thin-shell basis, LD points as handles
    report: dict = field(default_factory=dict)


def refine_similarity(surface: Surface, points: np.ndarray, initial: Similarity, ld: np.ndarray | None = None,
                      st: tuple[np.ndarray, np.ndarray] | None = None, st_weight: float = 1.0,
                      ld_distance: float | None = None, iterations: int = 30, trim: float = 0.8,
                      with_scale: bool = True) -> Similarity:
    """ICP-style refinement of a similarity transform that reduces the LD-to-skin error.

    Each iteration pulls the LD points (given, or chosen afresh with :func:`choose_ld_points`'s
    distance rule) towards the skin point below them lifted by their median height above the skin
    (so the accessory keeps its own clearance, only its tilt and placement change), keeps the
    ``trim`` fraction with the smallest residuals (robust to strands that leave the skin), and
    solves the weighted Umeyama problem with the ST pairs (total weight ``st_weight`` times the LD
    points' total) added, so given correspondences keep the fit from sliding.
    """
    from .feature_points import LD_DISTANCE_EDGES, mean_edge_length

    if ld_distance is None:
        ld_distance = LD_DISTANCE_EDGES * mean_edge_length(surface.V, surface.F)
    sim = initial
    for _ in range(iterations):
        moved = sim.apply(points)
        idx = ld if ld is not None else np.flatnonzero(np.abs(surface.closest(moved).signed_distance) <= ld_distance)
        if len(idx) < 3:
            break
        hit = surface.closest(moved[idx])
        normal = np.einsum("ij,ijd->id", hit.weights, surface.normals[surface.F[hit.triangle]])
        lift = np.median(hit.signed_distance)
        target = hit.point + lift * normal
        residual = np.linalg.norm(moved[idx] - target, axis=1)
        keep = residual <= np.quantile(residual, trim)
        src, dst = points[idx][keep], target[keep]
        w = np.ones(len(src))
        if st is not None:
            src = np.concatenate([src, st[0]])
            dst = np.concatenate([dst, st[1]])
            w = np.concatenate([w, np.full(len(st[0]), st_weight * len(w) / len(st[0]))])
        new = umeyama(src, dst, w, with_scale=with_scale)
        step = np.abs(new.apply(points) - moved).max()
        sim = new
        if step < 1e-6 * ld_distance:
            break
    return sim


def register_accessory(face: PolyMesh, accessory: PolyMesh, st: tuple[np.ndarray, np.ndarray] | None = None,
                       ld: np.ndarray | None = None, rule: str = "triangle", refine: bool = True,
                       ld_distance: float | None = None, ks: float = 0.1, kb: float = 1.0) -> Registration:
    """Fit ``accessory`` onto ``face`` and bind it so that it can follow the face.

    Parameters
    ----------
    face, accessory : PolyMesh in the same units; the accessory roughly placed (or ST given).
    st : optional ST correspondences ``(accessory_points (g, 3), face_points (g, 3))``, g >= 3; the
        similarity starts from their Umeyama fit, else from the accessory's current placement.
    ld : optional LD vertex indices of the accessory; chosen by :func:`choose_ld_points` otherwise.
    rule : "triangle" (closest point, barycentric) or "vertex" (the paper's nearest face vertex).
    refine : run :func:`refine_similarity` after the initial transform.
    ks, kb : the accessory's thin-shell weights.
    """
    tris = mesh_triangles(face)
    surface = Surface(face.vertices, tris)
    if st is not None:
        st = (np.asarray(st[0], dtype=np.float64).reshape(-1, 3), np.asarray(st[1], dtype=np.float64).reshape(-1, 3))
        initial = umeyama(st[0], st[1])
    else:
        initial = Similarity()
    if ld is not None:
        ld = np.unique(np.asarray(ld, dtype=np.int64))
        if len(ld) == 0 or ld.min() < 0 or ld.max() >= accessory.n_vertices:
            raise InvalidInputError("LD point indices must be vertices of the accessory")
    sim = refine_similarity(surface, accessory.vertices, initial, ld, st, ld_distance=ld_distance) if refine else initial
    aligned = sim.apply(accessory.vertices)
    if ld is None:
        ld = choose_ld_points(surface, accessory, aligned, ld_distance)
    binding = bind(face, surface, aligned[ld], ld, accessory.n_vertices, rule)
    pull = binding.targets(face.vertices) - aligned[ld]
    basis = DeformationBasis(ks=ks, kb=kb).fit((aligned, mesh_triangles(accessory)), ld)
    vertices = aligned + basis.apply(pull)
    gap = surface.closest(vertices[ld]).signed_distance
    report = {"ld_points": int(len(ld)), "ld_pull_mean": float(np.linalg.norm(pull, axis=1).mean()),
              "ld_pull_max": float(np.linalg.norm(pull, axis=1).max()),
              "ld_height_median": float(np.median(gap)), "scale": float(sim.scale)}
    log.info("registered accessory: %s", report)
    return Registration(sim, aligned, vertices, binding, basis, report)
