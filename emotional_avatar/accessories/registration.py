"""Registering an accessory on a face (Cho et al. 2015, Sec. 3): similarity transform, then linear deformation."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from ..deform import DeformationBasis, mesh_triangles
from ..errors import AvatarError, InvalidInputError
from ..mesh import PolyMesh
from .binding import Binding, bind
from ..geometry.closest import Surface
from .anchors import face_anchors
from .contact_fit import fit_from_starts, fit_on_skin
from .rigid import contact_points, default_motion
from .feature_points import LD_DISTANCE_EDGES, choose_ld_points, mean_edge_length
from ..geometry.similarity import Similarity, umeyama

log = logging.getLogger(__name__)


class RegistrationError(AvatarError):
    """A registration that cannot be trusted (the fit from the current placement did not converge)."""


# Thin layers on the skin (brows, lashes, a moustache) sit within about 1% of the head's height of it
# all over: a wider window above the skin and a narrower one below fit them best
# (bench/accessory_registration.py: eyebrow001 0.39% mean from its true placement, against 0.52%).
THIN_LAYERS = ("eyebrow", "brow", "eyelash", "lash", "moustache", "mustache")
# They are fitted from several starts (contact_fit.fit_from_starts): cheap for them, and a thin layer can settle
# tilted across the face from an unlucky start; hair, measured, ends at the same fit from any rough placement.
THIN_PROFILE = {"windows": (0.03, 0.02, 0.012, 0.008, 0.005), "below_wider": 1.5, "restarts": True}
# What rests on the cranium's smooth skin, not on the ears or the face's features: hair and hats, by the name,
# or, when the name says nothing (MakeHuman's "short02"), by reaching within CROWN head heights of the top.
ON_CRANIUM = ("hair", "hat", "cap", "helmet", "wig", "ponytail", "braid", "bun")
ON_FEATURES = ("beard", "moustache", "mustache", "glasses", "spectacle", "earring", "teeth", "tongue")
CRANIUM_PROFILE = {"smooth_skin_only": True}
CROWN = 0.1
RIGID_CONTACT = 0.005           # a prop's contact points: its vertices this close to the skin (x head height)


@dataclass
class Registration:
    """An accessory fitted to a face, with what is needed to make it follow the face."""

    similarity: Similarity
    aligned: np.ndarray          # (n, 3) accessory vertices after the similarity transform
    vertices: np.ndarray         # (n, 3) after the LD deformation: the fitted accessory
    binding: Binding
    basis: DeformationBasis | None   # the accessory's own thin-shell basis, LD points as handles (None: rigid)
    report: dict = field(default_factory=dict)

    def follower(self):
        """The follower that moves the fitted accessory with the face (rigid or deforming, by the binding)."""
        from .follow import AccessoryFollower
        from .rigid import RigidFollower

        if self.binding.motion == "rigid":
            return RigidFollower(self.binding, self.vertices)
        return AccessoryFollower(self.binding, self.basis)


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
                       conform: float | str | None = None, ks: float = 0.1, kb: float = 1.0,
                       name: str = "", initial: Similarity | None = None, motion: str = "deform",
                       landmarks: dict | None = None) -> Registration:
    """Fit ``accessory`` onto ``face`` and bind it so that it can follow the face.

    Parameters
    ----------
    face, accessory : PolyMesh in the same units; the accessory roughly placed (or ST given).
    st : optional ST correspondences ``(accessory_points (g, 3), face_points (g, 3))``, g >= 3; the
        similarity starts from their Umeyama fit, else from the accessory's current placement.
    ld : optional LD vertex indices of the accessory; chosen by :func:`choose_ld_points` otherwise.
    rule : "triangle" (closest point, barycentric) or "vertex" (the paper's nearest face vertex).
    refine : fit the similarity further after the initial transform. ``None`` (default): only
        without ST pairs, by :func:`contact_fit.fit_on_skin` (scale included, robust to what stands
        off the skin; its windows chosen by the accessory's ``name``); with ST pairs and ``refine=True``,
        by :func:`refine_similarity`. Measured on the MakeHuman accessories (bench/accessory_truth.py), refining an
        ST fit pulls the contact layer to a single clearance and mostly loses accuracy (mean error
        short02 0.0199 -> 0.0225 dm, ponytail 0.044 -> 0.047, eyebrow 0.0072 -> 0.0068), while from
        the current placement alone it is what brings the accessory down onto the skin (short02
        0.057 -> 0.023, ponytail 0.096 -> 0.054, eyebrow 0.086 -> 0.063).
    ld_distance : LD-point distance from the skin for the automatic choice.
    clearance : height above the skin for the accessory's contact layer while refining (see
        :func:`refine_similarity` for the default).
    conform : ``None`` keeps the LD points' heights above the skin after the similarity (right for
        an accessory already shaped for this face); a height pulls every LD point to that height
        above the skin, so that an accessory made for another face takes this one's shape;
        ``"contact"`` (the default without ST pairs) pulls the contact layer out of the skin (LD points
        below it come up to it); an ``(n,)`` array gives each accessory vertex its own height (an asset
        moved from the head it was made for keeps its clearances on this one).
    ks, kb : the accessory's thin-shell weights.
    name : the accessory's name; "eyebrow", "eyelash", "moustache" (thin layers on the skin) pick the
        contact fit's narrower profile; hair and hats (by the name, or, for a name that says nothing, an
        accessory reaching the top of the head) rest on the cranium's smooth skin only (:func:`contact_profile`).
    initial : starting similarity without ST pairs (default: the current placement).
    motion : "deform" (the thin-shell deformation over the LD points), "rigid" (a prop: only the
        similarity; its contact points, the vertices touching the skin, are bound and it never bends)
        or "auto" (:func:`rigid.default_motion`: by the name, else by how much of it touches the skin).
    landmarks : the face's FaceMesh landmarks ``{id: (3,)}`` (its handles), when known: a named accessory
        (brows, moustache, beard) is anchored to them in the fit without ST points (:mod:`anchors`).

    The report holds the contact layer's gap (mean and worst height of the LD points above the skin
    after the deformation), the penetration (deepest accessory vertex under the skin), and, without
    ST pairs, whether the contact fit converged (``converged``).
    """
    tris = mesh_triangles(face)
    surface = Surface(face.vertices, tris)
    head_height = float(np.ptp(face.vertices[:, 1])) or 1.0
    if st is not None:
        st = (np.asarray(st[0], dtype=np.float64).reshape(-1, 3), np.asarray(st[1], dtype=np.float64).reshape(-1, 3))
        initial = umeyama(st[0], st[1])
    elif initial is None:
        initial = Similarity()
    if ld is not None:
        ld = np.unique(np.asarray(ld, dtype=np.int64))
        if len(ld) == 0 or ld.min() < 0 or ld.max() >= accessory.n_vertices:
            raise InvalidInputError("LD point indices must be vertices of the accessory")
    if refine is None:
        refine = st is None
    if isinstance(conform, np.ndarray) and conform.shape != (accessory.n_vertices,):
        raise InvalidInputError("per-vertex heights (conform) must give one height per accessory vertex")
    if motion == "auto":         # from the placement as given: a prop is told by its few touching points
        start = initial.apply(accessory.vertices)
        touching = float(np.mean(np.abs(surface.closest(start).signed_distance) <= RIGID_CONTACT * head_height))
        motion = default_motion(name, touching)
    fit = None
    if refine and st is None:
        # a prop keeps its own size (glasses are not stretched to a head); the rest are fitted with scale
        start = initial.apply(accessory.vertices)
        anchors = face_anchors(name, start, landmarks or {})
        crown = start[:, 1].max() > face.vertices[:, 1].max() - CROWN * head_height
        profile = contact_profile(name, crown)
        fitter = fit_from_starts if profile.pop("restarts", False) else fit_on_skin
        fit = fitter(surface, accessory.vertices, head_height, initial, with_scale=motion != "rigid",
                     anchors=anchors, **profile)
        sim = fit.similarity
        if conform is None:
            conform = "contact"
    elif refine:
        sim = refine_similarity(surface, accessory.vertices, initial, ld, st, clearance=clearance)
    else:
        sim = initial
    aligned = sim.apply(accessory.vertices)
    if motion == "rigid":
        return _register_rigid(face, surface, accessory, sim, aligned, ld, rule, ld_distance, head_height, fit)
    if motion != "deform":
        raise InvalidInputError(f"unknown accessory motion {motion!r} (choose deform or rigid)")
    if ld is None:
        ld = choose_ld_points(surface, accessory, aligned, ld_distance)
    binding = _bind_ld(face, surface, accessory, aligned[ld], ld, rule, conform, ld_distance)
    binding.ks, binding.kb = ks, kb
    pull = binding.targets(face.vertices) - aligned[ld]
    basis = DeformationBasis(ks=ks, kb=kb).fit((aligned, mesh_triangles(accessory)), ld)
    vertices = aligned + basis.apply(pull)
    report = {"ld_points": int(len(ld)), "ld_pull_mean": float(np.linalg.norm(pull, axis=1).mean()),
              "ld_pull_max": float(np.linalg.norm(pull, axis=1).max()), "scale": float(sim.scale),
              "head_height": head_height, "motion": "deform",
              **fit_quality(surface, vertices, ld, ld_distance, None if fit is None else fit.contact)}
    if fit is not None:
        report.update(converged=fit.converged, fit_steps=fit.steps, contact_points=int(len(fit.contact)),
                      anchors=len(anchors))
    log.info("registered accessory: %s", report)
    return Registration(sim, aligned, vertices, binding, basis, report)


def _register_rigid(face, surface, accessory, sim, aligned, ld, rule, ld_distance, head_height, fit) -> Registration:
    """A rigid prop: placed by the similarity alone, its contact points (within RIGID_CONTACT head heights of
    the skin: the pads, the tips) bound where they are."""
    near = ld_distance if ld_distance is not None else RIGID_CONTACT * head_height
    if ld is None:
        ld = contact_points(surface.closest(aligned).signed_distance, near)
    binding = bind(face, surface, aligned[ld], ld, accessory.n_vertices, rule, None)
    binding.motion = "rigid"
    report = {"ld_points": int(len(ld)), "ld_pull_mean": 0.0, "ld_pull_max": 0.0, "scale": float(sim.scale),
              "head_height": head_height, "motion": "rigid", **fit_quality(surface, aligned, ld, ld_distance, ld)}
    if fit is not None:
        report.update(converged=fit.converged, fit_steps=fit.steps, contact_points=int(len(fit.contact)))
    return Registration(sim, aligned, aligned.copy(), binding, None, report)


def contact_profile(name: str, covers_crown: bool = False) -> dict:
    """The contact fit's settings for an accessory called ``name`` (see ``contact_fit``): thin layers' windows,
    the cranium's smooth skin only for hair and hats (``covers_crown``: it reaches the top of the head, for
    names that say nothing), the default settings otherwise."""
    lowered = name.lower()
    if any(word in lowered for word in THIN_LAYERS):
        return dict(THIN_PROFILE)
    if any(word in lowered for word in ON_FEATURES):
        return {}
    return dict(CRANIUM_PROFILE) if covers_crown or any(word in lowered for word in ON_CRANIUM) else {}


def _bind_ld(face: PolyMesh, surface: Surface, accessory: PolyMesh, points: np.ndarray, ld: np.ndarray, rule: str,
             conform, ld_distance: float | None) -> Binding:
    """The binding of the LD points; ``conform="contact"`` moves the touching ones onto the skin first."""
    if isinstance(conform, np.ndarray):          # a height above the skin per accessory vertex
        hit = surface.closest(points)
        normal = np.einsum("ij,ijd->id", hit.weights, surface.normals[surface.F[hit.triangle]])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
        return bind(face, surface, hit.point + conform[ld][:, None] * normal, ld, accessory.n_vertices, rule, None)
    if conform != "contact":
        return bind(face, surface, points, ld, accessory.n_vertices, rule, conform)
    hit = surface.closest(points)
    normal = np.einsum("ij,ijd->id", hit.weights, surface.normals[surface.F[hit.triangle]])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    h = hit.signed_distance
    near = ld_distance if ld_distance is not None else LD_DISTANCE_EDGES * mean_edge_length(surface.V, surface.F)
    layer = np.abs(h) <= near
    if np.any(layer):
        target = h.copy()
        target[layer] = np.maximum(h[layer], 0.0)
        points = points + (target - h)[:, None] * normal
    return bind(face, surface, points, ld, accessory.n_vertices, rule, None)


def fit_quality(surface: Surface, vertices: np.ndarray, ld: np.ndarray, ld_distance: float | None = None,
                contact: np.ndarray | None = None) -> dict:
    """What a user checks after registering: the contact layer's gap and the accessory's penetration.

    ``gap_mean`` / ``gap_worst``: the distance from the skin of the contact layer (``contact``: the
    vertices the contact fit found touching; else the LD points within the LD distance);
    ``penetration``: the depth of the deepest accessory vertex under the skin (0 if none), ignoring
    vertices whose closest skin point is on the face's open boundary.
    """
    from .contact_fit import open_boundary_triangles

    near = ld_distance if ld_distance is not None else LD_DISTANCE_EDGES * mean_edge_length(surface.V, surface.F)
    hit = surface.closest(vertices)
    h = hit.signed_distance
    inside = ~open_boundary_triangles(surface.F)[hit.triangle]
    if contact is not None and len(contact):
        gaps = np.abs(h[contact])
    else:
        layer = np.abs(h[ld]) <= near
        gaps = np.abs(h[ld][layer]) if np.any(layer) else np.zeros(1)
    below = inside & (h < 0)
    return {"gap_mean": float(gaps.mean()), "gap_worst": float(gaps.max()),
            "penetration": float(-h[below].min()) if np.any(below) else 0.0,
            "ld_height_median": float(np.median(h[ld]))}
