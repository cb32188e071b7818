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
from ..geometry.similarity import Similarity, umeyama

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
                      clearance: float | None = None, contact: float = 0.25, iterations: int = 30,
                      with_scale: bool | None = None) -> Similarity:
    """ICP-style refinement of a similarity transform that reduces the LD-to-skin error.

    The LD-to-skin error is measured on the accessory's contact layer: of the LD points (given, or
    else all vertices), the ``contact`` fraction nearest to the skin in the current placement. Each
    iteration pulls those points to the skin point below them lifted by ``clearance`` and solves the
    weighted Umeyama problem, with the ST pairs (total weight ``st_weight`` times the contact
    points') added so that given correspondences keep the fit from sliding along the skin: without
    them a shell on a round head is only pinned in the normal direction.

    Defaults follow what the inputs can pin down. ``clearance=None``: with ST pairs, the contact
    layer's median height after the initial fit (the ST fit knows the accessory's stand-off);
    without, 0 (the contact layer touches the skin). ``with_scale=None``: scale is refined only
    with ST pairs; pulled onto a curved skin alone, a patch would shrink to fit the curvature.
    """
    candidates = np.arange(len(points)) if ld is None else ld
    sim = initial
    if with_scale is None:
        with_scale = st is not None
    if clearance is None:
        clearance = 0.0
        if st is not None:
            height = surface.closest(sim.apply(points[candidates])).signed_distance
            clearance = float(np.median(height[np.abs(height) <= np.quantile(np.abs(height), contact)]))
    scale_of_points = float(np.linalg.norm(np.ptp(points, axis=0))) or 1.0
    for _ in range(iterations):
        moved = sim.apply(points[candidates])
        hit = surface.closest(moved)
        height = hit.signed_distance
        layer = np.abs(height) <= np.quantile(np.abs(height), contact)
        if layer.sum() < 3:
            break
        normal = np.einsum("ij,ijd->id", hit.weights, surface.normals[surface.F[hit.triangle]])
        src = points[candidates][layer]
        dst = hit.point[layer] + clearance * normal[layer]
        w = np.ones(len(src))
        if st is not None:
            src = np.concatenate([src, st[0]])
            dst = np.concatenate([dst, st[1]])
            w = np.concatenate([w, np.full(len(st[0]), st_weight * len(w) / len(st[0]))])
        new = umeyama(src, dst, w, with_scale=with_scale)
        step = np.abs(new.apply(points) - sim.apply(points)).max()
        sim = new
        if step < 1e-7 * scale_of_points:
            break
    return sim


def register_accessory(face: PolyMesh, accessory: PolyMesh, st: tuple[np.ndarray, np.ndarray] | None = None,
                       ld: np.ndarray | None = None, rule: str = "triangle", refine: bool | None = None,
                       ld_distance: float | None = None, clearance: float | None = None,
                       conform: float | None = None, ks: float = 0.1, kb: float = 1.0) -> Registration:
    """Fit ``accessory`` onto ``face`` and bind it so that it can follow the face.

    Parameters
    ----------
    face, accessory : PolyMesh in the same units; the accessory roughly placed (or ST given).
    st : optional ST correspondences ``(accessory_points (g, 3), face_points (g, 3))``, g >= 3; the
        similarity starts from their Umeyama fit, else from the accessory's current placement.
    ld : optional LD vertex indices of the accessory; chosen by :func:`choose_ld_points` otherwise.
    rule : "triangle" (closest point, barycentric) or "vertex" (the paper's nearest face vertex).
    refine : run :func:`refine_similarity` after the initial transform. ``None`` (default): only
        without ST pairs. Measured on the MakeHuman accessories (bench/accessory_truth.py), refining an
        ST fit pulls the contact layer to a single clearance and mostly loses accuracy (mean error
        short02 0.0199 -> 0.0225 dm, ponytail 0.044 -> 0.047, eyebrow 0.0072 -> 0.0068), while from
        the current placement alone it is what brings the accessory down onto the skin (short02
        0.057 -> 0.023, ponytail 0.096 -> 0.054, eyebrow 0.086 -> 0.063).
    ld_distance : LD-point distance from the skin for the automatic choice.
    clearance : height above the skin for the accessory's contact layer while refining (see
        :func:`refine_similarity` for the default).
    conform : ``None`` keeps the LD points' heights above the skin after the similarity (right for
        an accessory already shaped for this face); a height pulls every LD point to that height
        above the skin, so that an accessory made for another face takes this one's shape.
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
    if refine is None:
        refine = st is None
    sim = refine_similarity(surface, accessory.vertices, initial, ld, st, clearance=clearance) if refine else initial
    aligned = sim.apply(accessory.vertices)
    if ld is None:
        ld = choose_ld_points(surface, accessory, aligned, ld_distance)
    binding = bind(face, surface, aligned[ld], ld, accessory.n_vertices, rule, conform)
    binding.ks, binding.kb = ks, kb
    pull = binding.targets(face.vertices) - aligned[ld]
    basis = DeformationBasis(ks=ks, kb=kb).fit((aligned, mesh_triangles(accessory)), ld)
    vertices = aligned + basis.apply(pull)
    gap = surface.closest(vertices[ld]).signed_distance
    report = {"ld_points": int(len(ld)), "ld_pull_mean": float(np.linalg.norm(pull, axis=1).mean()),
              "ld_pull_max": float(np.linalg.norm(pull, axis=1).max()),
              "ld_height_median": float(np.median(gap)), "scale": float(sim.scale)}
    log.info("registered accessory: %s", report)
    return Registration(sim, aligned, vertices, binding, basis, report)
