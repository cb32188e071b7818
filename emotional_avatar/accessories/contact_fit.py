"""A similarity (scale included) that sets an accessory down on the skin from a rough placement, without ST points.

The accessory's surfaces that touch or nearly touch the skin decide the fit; the parts that stand off
(hair volume, a brim, a beard's length) must not. Each step is a point-to-plane Gauss-Newton step of
the linearised similarity (rotation, translation, scale) over robust (Tukey) weights of the heights
above the skin; the robust window shrinks from 1.5% of the head's height to a quarter percent,
so what stands off drops out while the contact layer is found. Points below the skin get a window
four times as wide as points above it: an accessory rests on the skin, so sinking in costs more than
standing off. Closest points on the face's open boundary (the neck cut) are ignored: what lies there
belongs to a body the face mesh does not have; for hair, so is the neck near the cut (``boundary_margin``).
Hair rests on the cranium, not on the ears or the face's features: with ``smooth_skin_only`` the skin
counts only where it is smooth at the scale of a few percent of the head's height (``rough_triangles``).
Measured (bench/accessory_registration.py --diagnose): MakeHuman's short02 otherwise sinks onto the ears, which
tilts the whole fit (1.1 deg; 0.58 % of the head's height mean error from its own placement, 0.32 % without).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from ..geometry.similarity import Similarity
from ..geometry.closest import Surface, vertex_normals

# Robust windows, as fractions of the head's height (measured on the MakeHuman proxies, bench/accessory_registration.py)
WINDOWS = (0.015, 0.01, 0.006, 0.004, 0.0025)
BELOW_WIDER = 4.0               # window below the skin, relative to the one above it
STEPS_PER_WINDOW = 8
FINAL_STEPS = 40                # the last window settles the fit: more steps, halved when they flip back and forth
MIN_CONTACT = 10                # fewer contact points than this: the fit is not determined
STEP_TOLERANCE = 1e-5           # a window is done when a step moves no vertex more than this (x head height)
CONVERGED = 1e-3                # converged: the last SETTLE steps moved no vertex more than this (x head height)
SETTLE = 5
ANCHOR_WEIGHT = 0.1             # all anchors together weigh a tenth of the contact layer: at 0.5, with the handles
#                                 placed symmetrically (issue 14), the brows' left-right pins pulled eyebrow001 0.64%
#                                 of the head height off (0.43% at 0.1, 0.38% unpinned; bench seed 4242, 5 runs)
# Smooth skin: the vertex normals within SMOOTH_RADIUS head heights of a vertex turn by less than
# SMOOTH_LIMIT on average (mean of 1 - n.n'); a sphere of the head's size gives ~0.002, ears and lips > 0.1.
# Chosen on the foreign head of bench/accessory_registration.py (short02: 0.645 % -> 0.395 % mean error from
# its placement; flat for limits 0.03-0.1), not on the default head whose figures are reported.
SMOOTH_RADIUS = 0.03
SMOOTH_LIMIT = 0.03
RESTART_DEGREES = 4.0           # restarts: a rough placement's rotation error (issue 15), about each axis
# A fit that turns the accessory by more than this or rescales it by more than this fraction corrects more than a
# rough placement errs (4 deg, 3 %): among restarts it is not a candidate (a brow patch shrunk to half its size
# touches the skin better, and is wrong)
PLAUSIBLE_DEGREES = 10.0
PLAUSIBLE_SCALE = 0.1
RESTART_SAMPLE = 500            # the starts are compared on at most this many of the accessory's vertices


@dataclass
class ContactFit:
    """The result of :func:`fit_on_skin`."""

    similarity: Similarity
    converged: bool
    contact: np.ndarray          # (c,) int64 accessory vertices the final window counted as touching
    steps: int
    last_step: float             # largest vertex motion of the last step, in head heights


def open_boundary_triangles(F: np.ndarray) -> np.ndarray:
    """``(m,) bool``: triangles with an edge used by one triangle only (an open cut of the mesh)."""
    edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, inverse, counts = np.unique(edges, axis=0, return_inverse=True, return_counts=True)
    single = (counts[inverse.ravel()] == 1).reshape(3, -1)
    return single.any(axis=0)


def _heights(surface: Surface, X: np.ndarray):
    hit = surface.closest(X)
    normal = np.einsum("ij,ijd->id", hit.weights, surface.normals[surface.F[hit.triangle]])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    return hit, normal, np.einsum("ij,ij->i", X - hit.point, normal)


def tukey(r: np.ndarray, above: float, below: float) -> np.ndarray:
    """Tukey's biweight of residuals ``r``, with different windows on the two sides of zero."""
    width = np.where(r < 0, below, above)
    return np.where(np.abs(r) < width, (1 - (r / width) ** 2) ** 2, 0.0)


def _step(X: np.ndarray, normal: np.ndarray, r: np.ndarray, w: np.ndarray, with_scale: bool,
          fraction: float = 1.0) -> Similarity:
    """The weighted point-to-plane least-squares similarity step (about the weighted centroid)."""
    centre = w @ X / w.sum()
    Xc = X - centre
    J = np.hstack([np.cross(Xc, normal), normal, np.einsum("ij,ij->i", Xc, normal)[:, None]])
    if not with_scale:
        J = J[:, :6]
    A = (J * w[:, None]).T @ J
    A += 1e-12 * np.trace(A) * np.eye(len(A))
    x = fraction * np.linalg.solve(A, -(J * w[:, None]).T @ r)
    rot = Rotation.from_rotvec(x[:3]).as_matrix()
    scale = 1.0 + (x[6] if with_scale else 0.0)
    return Similarity(scale, rot, centre - scale * rot @ centre + x[3:6])


def rough_triangles(V: np.ndarray, F: np.ndarray, radius: float, limit: float = SMOOTH_LIMIT) -> np.ndarray:
    """``(m,) bool``: triangles with a corner where the surface is not smooth at the scale ``radius`` (mesh
    units): the mean of ``1 - n . n'`` over the vertices within ``radius`` (itself included) exceeds ``limit``."""
    normals = vertex_normals(V, F)
    pairs = cKDTree(V).query_pairs(radius, output_type="ndarray")
    bend = 1.0 - np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]])
    total = np.bincount(pairs.ravel(), weights=np.repeat(bend, 2), minlength=len(V))
    count = np.bincount(pairs.ravel(), minlength=len(V)) + 1.0
    return (total / count > limit)[F].any(axis=1)


def near_boundary_triangles(F: np.ndarray, V: np.ndarray, distance: float) -> np.ndarray:
    """``(m,) bool``: triangles with a corner within ``distance`` of a vertex of the open boundary."""
    open_tris = open_boundary_triangles(F)
    if distance <= 0 or not np.any(open_tris):
        return open_tris
    ring = cKDTree(V[np.unique(F[open_tris])])
    near_vertex = ring.query(V, distance_upper_bound=distance)[0] <= distance
    return near_vertex[F].any(axis=1)


def _with_anchors(X, normal, h, w, anchors, weight, sim, P):
    """The fit's rows (points, directions, residuals, weights) with one row per anchor appended."""
    if not anchors:
        return X, normal, h, w
    share = weight * w.sum() / len(anchors)
    ax = np.array([sim.apply(P[a.vertices]).mean(axis=0) for a in anchors])
    axis = np.array([a.axis for a in anchors])
    r = np.einsum("ij,ij->i", ax - np.array([a.target for a in anchors]), axis)
    return (np.concatenate([X, ax]), np.concatenate([normal, axis]), np.concatenate([h, r]),
            np.concatenate([w, np.full(len(anchors), share)]))


def fit_on_skin(surface: Surface, points: np.ndarray, head_height: float, initial: Similarity | None = None,
                ignore_triangles: np.ndarray | None = None, with_scale: bool = True,
                windows=WINDOWS, below_wider: float = BELOW_WIDER, boundary_margin: float = 0.0,
                anchors=(), anchor_weight: float = ANCHOR_WEIGHT, smooth_skin_only: bool = False) -> ContactFit:
    """Similarity putting the touching part of ``points (n, 3)`` onto ``surface``, from ``initial``.

    ``head_height`` sets the robust windows' size (mesh units). ``ignore_triangles (m,) bool`` marks
    face triangles whose closest points do not count (default: the open boundary's, widened by
    ``boundary_margin`` head heights). ``windows`` (fractions of ``head_height``) and ``below_wider``
    set the robust windows above and below the skin. ``anchors`` (:class:`anchors.Anchor`) pin parts of
    the accessory to face landmarks along one axis, each with ``anchor_weight`` times the contact weight.
    ``smooth_skin_only`` also ignores the skin that is not smooth (:func:`rough_triangles`): for hair and hats.
    ``converged`` is False when the last steps did not settle or too few points touch at the end.
    """
    P = np.asarray(points, dtype=np.float64)
    sim = initial or Similarity()
    ignore_triangles = ignored_triangles(surface, head_height, ignore_triangles, boundary_margin, smooth_skin_only)
    steps, moved, w, recent = 0, np.inf, np.zeros(len(P)), []
    for number, window in enumerate(windows):
        above = window * head_height
        final = number == len(windows) - 1
        for count in range(FINAL_STEPS if final else STEPS_PER_WINDOW):
            X = sim.apply(P)
            hit, normal, h = _heights(surface, X)
            w = tukey(h, above, below_wider * above)
            w[ignore_triangles[hit.triangle]] = 0.0
            if np.count_nonzero(w) < MIN_CONTACT:
                return ContactFit(sim, False, np.flatnonzero(w), steps, float(moved))
            # late in the last window, half steps: robust weights that switch on and off make full ones cycle
            rows = _with_anchors(X, normal, h, w, anchors, anchor_weight, sim, P)
            step = _step(*rows, with_scale, 0.5 if final else 1.0)
            sim = sim.then(step)
            steps += 1
            moved = np.abs(step.apply(X) - X).max() / head_height
            recent = (recent + [moved])[-SETTLE:]
            if moved < STEP_TOLERANCE:
                break
    settled = moved < STEP_TOLERANCE or (len(recent) == SETTLE and max(recent) < CONVERGED)
    converged = settled and np.count_nonzero(w) >= MIN_CONTACT
    return ContactFit(sim, bool(converged), np.flatnonzero(w > 0), steps, float(moved))


def ignored_triangles(surface: Surface, head_height: float, ignore_triangles: np.ndarray | None = None,
                      boundary_margin: float = 0.0, smooth_skin_only: bool = False) -> np.ndarray:
    """``(m,) bool``: the face triangles whose closest points the contact fit does not count (see fit_on_skin)."""
    if ignore_triangles is None:
        ignore_triangles = near_boundary_triangles(surface.F, surface.V, boundary_margin * head_height)
    if smooth_skin_only:
        ignore_triangles = ignore_triangles | rough_triangles(surface.V, surface.F, SMOOTH_RADIUS * head_height)
    return ignore_triangles


def contact_loss(surface: Surface, X: np.ndarray, head_height: float, window: float, below_wider: float,
                 ignore_triangles: np.ndarray) -> float:
    """Mean Tukey loss of the heights of ``X (n, 3)`` in the window ``window`` (x head height; ``below_wider``
    times wider below the skin): 0 for a vertex on the skin, 1 beyond the window or over an ignored triangle."""
    hit = surface.closest(X)
    width = np.where(hit.signed_distance < 0, below_wider, 1.0) * window * head_height
    r = np.minimum(np.abs(hit.signed_distance) / width, 1.0)
    loss = 1.0 - (1.0 - r ** 2) ** 3
    loss[ignore_triangles[hit.triangle]] = 1.0
    return float(loss.mean())


def rotated_starts(points: np.ndarray, initial: Similarity, degrees: float = RESTART_DEGREES) -> list[Similarity]:
    """``initial``, then ``initial`` followed by a turn of +-``degrees`` about each axis through the placed centroid."""
    centre = initial.apply(points).mean(axis=0)
    starts = [initial]
    for axis in np.eye(3):
        for sign in (-1.0, 1.0):
            rot = Rotation.from_rotvec(sign * np.deg2rad(degrees) * axis).as_matrix()
            starts.append(initial.then(Similarity(1.0, rot, centre - rot @ centre)))
    return starts


def fit_from_starts(surface: Surface, points: np.ndarray, head_height: float, initial: Similarity | None = None,
                    degrees: float = RESTART_DEGREES, **options) -> ContactFit:
    """:func:`fit_on_skin` from the best of ``initial`` and six starts turned by ``degrees`` (:func:`rotated_starts`):
    the start whose fit (on RESTART_SAMPLE vertices) is plausible (:func:`plausible`) and touches best (lowest
    :func:`contact_loss` in the last window).

    A thin layer on a curved face can settle tilted across it from an unlucky start (eyebrow001: 3 of 10
    rough placements 11-16 deg off, bench/accessory_registration.py); the right placement touches best."""
    P = np.asarray(points, dtype=np.float64)
    ignore = ignored_triangles(surface, head_height, options.pop("ignore_triangles", None),
                               options.pop("boundary_margin", 0.0), options.pop("smooth_skin_only", False))
    window = options.get("windows", WINDOWS)[-1]
    below = options.get("below_wider", BELOW_WIDER)
    initial = initial or Similarity()
    keep, sub_options = _subsample(len(P), options)
    best, best_key = initial, (True, np.inf)
    for start in rotated_starts(P, initial, degrees):
        fit = fit_on_skin(surface, P[keep], head_height, start, ignore_triangles=ignore, **sub_options)
        loss = contact_loss(surface, fit.similarity.apply(P[keep]), head_height, window, below, ignore)
        key = (not plausible(initial, fit.similarity), loss)          # plausible fits first, then by contact
        if key < best_key:
            best, best_key = start, key
    return fit_on_skin(surface, P, head_height, best, ignore_triangles=ignore, **options)


def _subsample(n: int, options: dict) -> tuple[np.ndarray, dict]:
    """At most RESTART_SAMPLE evenly spread vertex indices, and ``options`` with anchors renumbered to them."""
    keep = np.unique(np.linspace(0, n - 1, min(n, RESTART_SAMPLE)).astype(np.int64))
    position = np.full(n, -1)
    position[keep] = np.arange(len(keep))
    anchors = []
    for anchor in options.get("anchors", ()):
        kept = position[anchor.vertices]
        if np.any(kept >= 0):
            anchors.append(replace(anchor, vertices=kept[kept >= 0]))
    return keep, {**options, "anchors": anchors}


def plausible(initial: Similarity, fitted: Similarity) -> bool:
    """Whether ``fitted`` differs from ``initial`` as a rough placement could (PLAUSIBLE_DEGREES, PLAUSIBLE_SCALE)."""
    change = initial.inverse().then(fitted)
    degrees = np.rad2deg(Rotation.from_matrix(change.rotation).magnitude())
    return bool(degrees <= PLAUSIBLE_DEGREES and abs(change.scale - 1.0) <= PLAUSIBLE_SCALE)
