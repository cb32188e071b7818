"""Teeth, gums and a tongue made by code for the default avatar's mouth.

MakeHuman's base mesh marks where its teeth and tongue go with helper geometry (``helper-upper-teeth``,
``helper-lower-teeth``: a band each along the dental arch; ``helper-tongue``). Each jaw's arch is a
superellipse quadrant fitted to its helper seen from above (``fit_arch``); along it sit 16 crowns
(incisors, canines, premolars, molars: ``TOOTH_KINDS``) with their measured proportions (mesiodistal
width, labio-lingual depth, crown height in decimetres, after Wheeler's tables), scaled together to fill
the arch; the gums are a band swept along the arch over the crowns' necks, scalloped between teeth; the
tongue rests on the floor of the mouth inside the lower arch, as long as the tongue helper.

Everything is in the head's frame (decimetres, +Y up, the face looking along +Z). Each part is a closed
``PolyMesh`` whose ``groups`` say which polygons are "teeth", "gums" or "tongue" (material slots).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import InvalidInputError
from ..mesh import PolyMesh

#: per side, from the midline back: (kind, width, depth, crown height) in decimetres
UPPER_TEETH = (("incisor", 0.085, 0.070, 0.105), ("incisor", 0.066, 0.062, 0.090), ("canine", 0.076, 0.080, 0.100),
               ("premolar", 0.070, 0.090, 0.082), ("premolar", 0.067, 0.090, 0.076), ("molar", 0.100, 0.110, 0.072),
               ("molar", 0.090, 0.105, 0.068), ("molar", 0.085, 0.100, 0.064))
LOWER_TEETH = (("incisor", 0.053, 0.058, 0.090), ("incisor", 0.058, 0.062, 0.092), ("canine", 0.068, 0.075, 0.105),
               ("premolar", 0.070, 0.078, 0.085), ("premolar", 0.071, 0.082, 0.080), ("molar", 0.110, 0.102, 0.075),
               ("molar", 0.105, 0.098, 0.070), ("molar", 0.100, 0.095, 0.066))

#: crown profiles along its height (fractions: < 0 the root inside the gum, 0 the neck, 1 the tip), per kind:
#: (width factor, depth factor) at each height, the cross-section's squareness, where the tip's centre sits
#: (fraction of the height: below 1 a fossa between cusps, above a point), and the cusps' height
HEIGHTS = np.array([-0.35, -0.1, 0.0, 0.15, 0.35, 0.55, 0.72, 0.86, 0.95, 1.0])
TOOTH_KINDS = {
    "incisor": dict(width=[.62, .66, .70, .80, .92, .99, 1.0, 1.0, .98, .95],
                    depth=[.70, .76, .82, 1.0, .95, .80, .62, .45, .32, .22], squareness=2.4, cap=1.0, cusps=0.0),
    "canine": dict(width=[.62, .66, .70, .82, .95, 1.0, .92, .72, .45, .18],
                   depth=[.72, .78, .84, 1.0, .98, .92, .80, .62, .42, .22], squareness=2.2, cap=1.04, cusps=0.0),
    "premolar": dict(width=[.62, .66, .72, .85, .96, 1.0, 1.0, .96, .88, .74],
                     depth=[.72, .78, .84, .96, 1.0, 1.0, .98, .93, .85, .72], squareness=2.6, cap=0.9, cusps=0.05),
    "molar": dict(width=[.64, .68, .74, .88, .98, 1.0, 1.0, .98, .93, .86],
                  depth=[.66, .72, .80, .94, 1.0, 1.0, 1.0, .97, .92, .86], squareness=3.2, cap=0.88, cusps=0.06),
}
#: how far each kind's crown tips forward from upright (degrees): incisors most, molars stand upright
TILT = {"incisor": 18.0, "canine": 12.0, "premolar": 5.0, "molar": 0.0}
SEGMENTS = 12                  # vertices around each crown ring
CROWN_GAP = 0.97               # a crown fills this much of its place along the arch: the teeth read as separate
#: MakeHuman's mouth inside is a tight bag: the arch sits this much inside the helper's sides and front, so that
#: the cheeks and lips, drawn in by the expressions, stay clear of the teeth (tests/blender/test_teeth.py)
SIDE_INSET = 0.03
FRONT_SETBACK = 0.03
OVERJET = 0.035                # the lower incisors' labial faces sit this far behind the upper ones' (decimetres)
LOWER_INSET = 0.025            # and the lower molars' buccal faces this far inside the upper ones'
OVERBITE = 0.018               # and the upper incisors overlap the lower ones by this much vertically
BITE_GAP = 0.004               # the molars' cusps stop this short of each other (no coincident faces)
UPPER_SHOW = 0.04              # the upper incisal edges reach this far under the lips' slit (raised to it if higher)
LOWER_CLEARANCE = 0.006        # the lower ones stay this far under its lower edge
SLIT_SHARE = 0.6               # the slit shows what is behind its middle part (the corners close over the rest)
GUM_HEIGHT = 0.04              # from the gum margin to the ridge over the roots (upper, lower)
LOWER_GUM_HEIGHT = 0.03
GUM_MARGIN = 0.004             # how far the gum's margin stands out of the crown's neck
GUM_BULGE = 0.006              # and its thickest part, over the roots
PAPILLA = 0.3                  # the gum reaches this fraction of the crown's height down between teeth
GUM_STATIONS = 6               # gum cross-sections per tooth
TONGUE_RINGS, TONGUE_SEGMENTS = 18, 16
TONGUE_CLEARANCE = 0.014       # between the tongue's sides and the lower teeth's lingual faces
TONGUE_TIP_CLEARANCE = 0.02    # between its tip and the lower incisors
TONGUE_DROP = 0.04             # its top lies this far below the lower teeth's tips (a mouth at rest)
TONGUE_RISE = 0.02             # and its back this much higher: a tongue at rest lies low, the cavity above it dark
TONGUE_BACK = 0.5              # its root ends here: a rigid tongue reaching further back leaves the mouth as the jaw opens


@dataclass
class Arch:
    """One jaw's dental arch seen from above: ``(|x| / a)^n + ((z - back) / b)^n = 1`` for ``z >= back``,
    with the tips' height (the occlusal plane) a straight line in the arch length ``tip_height(s)``."""

    a: float                  # half-width at the back (decimetres)
    b: float                  # depth from the back to the front
    back: float               # z of the back end
    n: float                  # squareness (2: an ellipse; more: a U)
    tip: tuple[float, float]  # occlusal height at the midline and its slope per unit of arch length
    root: tuple[float, float]  # the helper's far edge (the roots' side) likewise

    def samples(self, count: int = 2000) -> tuple[np.ndarray, np.ndarray]:
        """``(points (count, 2) as (x, z) for x >= 0 from the front to the back, arch length (count,))``."""
        phi = np.linspace(0.0, np.pi / 2, count)
        x = self.a * np.sin(phi) ** (2 / self.n)
        z = self.back + self.b * np.cos(phi) ** (2 / self.n)
        points = np.stack([x, z], axis=1)
        length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        return points, length

    @property
    def length(self) -> float:
        """Arch length from the midline to the back end, one side."""
        return float(self.samples()[1][-1])

    def frame(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """At signed arch lengths ``s (k,)`` (> 0 the avatar's left, +x): points, tangents (towards the
        back) and outward normals, each ``(k, 3)`` at height 0."""
        s = np.asarray(s, dtype=np.float64)
        points, length = self.samples()
        side = np.where(s < 0, -1.0, 1.0)
        at = np.abs(s)
        x, z = np.interp(at, length, points[:, 0]), np.interp(at, length, points[:, 1])
        step = 1e-4
        x2, z2 = np.interp(at + step, length, points[:, 0]), np.interp(at + step, length, points[:, 1])
        x1, z1 = np.interp(at - step, length, points[:, 0]), np.interp(at - step, length, points[:, 1])
        tangent = np.stack([(x2 - x1) * side, np.zeros_like(s), z2 - z1], axis=1)
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        normal = np.stack([-tangent[:, 2] * side, np.zeros_like(s), tangent[:, 0] * side], axis=1)
        return np.stack([x * side, np.zeros_like(s), z], axis=1), tangent, normal

    def tip_height(self, s) -> np.ndarray:
        return self.tip[0] + self.tip[1] * np.abs(np.asarray(s, dtype=np.float64))

    def half_width_at(self, z) -> np.ndarray:
        """The arch's |x| at depth ``z`` (its back half-width behind the back end)."""
        t = np.clip((np.asarray(z, dtype=np.float64) - self.back) / self.b, 0.0, 1.0)
        return self.a * (1.0 - t ** self.n) ** (1.0 / self.n)


def _check_points(points, what: str) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 8 or not np.all(np.isfinite(p)):
        raise InvalidInputError(f"the {what} must be at least 8 finite 3D points, got shape {p.shape}")
    return p


def _fit_superellipse(x: np.ndarray, z: np.ndarray) -> tuple[float, float, float, float]:
    """``(a, b, back, n)`` of the superellipse quadrant through ``(|x|, z)`` (least squares on its implicit
    equation, the back end at the deepest point)."""
    back = float(z.min())

    def residual(q):
        a, b, n = q
        return (x / a) ** n + (np.clip(z - back, 0.0, None) / b) ** n - 1.0

    start = [x.max(), z.max() - back, 2.5]
    a, b, n = least_squares(residual, start, bounds=([1e-3, 1e-3, 1.2], [10.0, 10.0, 8.0])).x
    return float(a), float(b), back, float(n)


OUTER_BINS = 12                # angular sectors of the arch, seen from behind it, for telling its two faces apart
OUTER_BAND = 0.03              # a helper vertex this close to its sector's farthest is on the outer face
FRONT_WIDTH = 0.06             # the helper's incisal edge in front: its vertices this near the midline and the edge


def _outer_face(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Mask of a band's outer-face vertices: in each angular sector about the arch's back middle, those
    nearly as far from it as the farthest (the inner face is a tooth's depth nearer)."""
    radius = np.hypot(x, z - z.min())
    angle = np.arctan2(x, z - z.min())
    sector = np.clip((angle / (np.pi / 2) * OUTER_BINS).astype(int), 0, OUTER_BINS - 1)
    farthest = np.zeros(OUTER_BINS)
    np.maximum.at(farthest, sector, radius)
    outer = radius >= farthest[sector] - OUTER_BAND
    if outer.sum() < 4:
        raise InvalidInputError("the teeth helper has no outer face to fit the dental arch to")
    return outer


def fit_arch(helper: np.ndarray, tips_low: bool) -> Arch:
    """The labial (outer) curve of a teeth helper's band ``(m, 3)``; ``tips_low``: the crowns point down.

    The helper is a band with the teeth's outer and inner faces; the superellipse goes through the outer
    face's vertices (``_outer_face``), on which the crowns' labial faces sit, its front moved to the
    depth of the incisal edge. The tips' and roots' heights are straight-line fits of the
    band's lowest and highest points along the arch (its two edges).
    """
    p = _check_points(helper, "teeth helper")
    x, z = np.abs(p[:, 0]), p[:, 2]
    outer = _outer_face(x, z)
    arch = Arch(*_fit_superellipse(x[outer], z[outer]), (0.0, 0.0), (0.0, 0.0))
    # the front at the incisal edge's depth: the band's outer face leans, and the lips close in front of the edge
    edge_y = p[:, 1].min() if tips_low else p[:, 1].max()
    edge = (x < FRONT_WIDTH) & (np.abs(p[:, 1] - edge_y) < FRONT_WIDTH)
    if edge.any():
        arch.b = float(z[edge].max() - arch.back)
    points, length = arch.samples()
    nearest = np.argmin(((np.stack([x, z], axis=1)[:, None] - points[None]) ** 2).sum(-1), axis=1)
    s = length[nearest]
    bins = np.linspace(0.0, length[-1], 7)
    which = np.clip(np.digitize(s, bins) - 1, 0, 5)
    centre, low, high = [], [], []
    for k in range(6):
        y = p[which == k, 1]
        if len(y):
            centre.append(s[which == k].mean())
            low.append(y.min())
            high.append(y.max())
    tip, root = (low, high) if tips_low else (high, low)
    slope_tip, at_tip = np.polyfit(centre, tip, 1)
    slope_root, at_root = np.polyfit(centre, root, 1)
    arch.tip, arch.root = (float(at_tip), float(slope_tip)), (float(at_root), float(slope_root))
    return arch


def _power(c: np.ndarray, exponent: float) -> np.ndarray:
    return np.sign(c) * np.abs(c) ** exponent


def crown(kind: str, width: float, depth: float, height: float) -> tuple[np.ndarray, list[list[int]]]:
    """One tooth in its own frame: ``(vertices (m, 3) as (along the arch, outward, along the crown), polygons)``.

    Rings of a superellipse cross-section, narrower at the neck, shaped to the kind's tip (the chisel
    edge of an incisor, the point of a canine, the cusps of premolars and molars); the root end (inside
    the gum) and the tip are closed by fans.
    """
    shape = TOOTH_KINDS[kind]
    theta = np.linspace(0.0, 2 * np.pi, SEGMENTS, endpoint=False)
    exponent = 2.0 / shape["squareness"]
    along, out = _power(np.cos(theta), exponent), _power(np.sin(theta), exponent)
    labial = np.sin(theta) ** 2 * 2 - 1            # +1 at the labial and lingual sides, -1 at the neighbours
    corners = -np.cos(4 * theta)                    # +1 at the four corners
    cusp_shape = labial if kind == "premolar" else corners
    rings = []
    for i, (h, wf, df) in enumerate(zip(HEIGHTS, shape["width"], shape["depth"])):
        centre = 0.3 * depth * (1.0 - df) if kind in ("incisor", "canine") else 0.0   # a chisel's flat front
        lift = shape["cusps"] * cusp_shape * (1.0 if i == len(HEIGHTS) - 1 else 0.5 if i == len(HEIGHTS) - 2 else 0)
        rings.append(np.stack([0.5 * width * wf * along, 0.5 * depth * df * out + centre,
                               np.full(SEGMENTS, h * height) + lift * height], axis=1))
    top_centre = 0.3 * depth * (1.0 - shape["depth"][-1]) if kind in ("incisor", "canine") else 0.0
    vertices = np.vstack([*rings, [[0.0, 0.0, (HEIGHTS[0] - 0.05) * height]], [[0.0, top_centre, shape["cap"] * height]]])
    return vertices, _tube_polygons(len(HEIGHTS), SEGMENTS, closed_ends=(len(vertices) - 2, len(vertices) - 1))


def _tube_polygons(rings: int, segments: int, closed_ends: tuple[int, int]) -> list[list[int]]:
    """Quads between consecutive rings of ``segments`` vertices, and fans to the two end vertices."""
    polygons = []
    for r in range(rings - 1):
        for j in range(segments):
            k = (j + 1) % segments
            polygons.append([r * segments + j, r * segments + k, (r + 1) * segments + k, (r + 1) * segments + j])
    first, last = closed_ends
    polygons += [[first, (j + 1) % segments, j] for j in range(segments)]
    top = (rings - 1) * segments
    polygons += [[last, top + j, top + (j + 1) % segments] for j in range(segments)]
    return polygons


def signed_volume(vertices: np.ndarray, polygons: list[list[int]]) -> float:
    """Volume enclosed by closed polygons (fan-triangulated): positive when their normals point outwards."""
    total = 0.0
    for poly in polygons:
        a = vertices[poly[0]]
        for b, c in zip(vertices[poly[1:-1]], vertices[poly[2:]]):
            total += float(np.dot(a, np.cross(b, c)))
    return total / 6.0


def _outward(vertices: np.ndarray, polygons: list[list[int]]) -> list[list[int]]:
    """The polygons wound so that their normals point out of the closed surface."""
    return polygons if signed_volume(vertices, polygons) > 0 else [list(reversed(p)) for p in polygons]


def _places(arch: Arch, teeth) -> tuple[np.ndarray, np.ndarray, float]:
    """Arch lengths of each tooth's start and end (one side, from the midline), and the size scale used."""
    widths = np.array([t[1] for t in teeth])
    scale = arch.length / widths.sum()
    ends = np.cumsum(widths * scale)
    return np.concatenate([[0.0], ends[:-1]]), ends, float(scale)


@dataclass
class Dentition:
    """One jaw's teeth and gums as arrays, before they are joined into a mesh."""

    teeth: list[tuple[np.ndarray, list[list[int]]]]
    gums: tuple[np.ndarray, list[list[int]]]


def _axes(normal: np.ndarray, vertical: np.ndarray, tilt) -> tuple[np.ndarray, np.ndarray]:
    """(crown axis from the neck to the tip, outward across it) for crowns tipped forward by ``tilt`` (radians)."""
    tilt = np.asarray(tilt, dtype=np.float64)[..., None]
    return vertical * np.cos(tilt) + normal * np.sin(tilt), normal * np.cos(tilt) - vertical * np.sin(tilt)


def _jaw(arch: Arch, teeth, down: bool, tips: np.ndarray) -> Dentition:
    """Crowns and gums along ``arch``; ``down``: the crowns point down (upper jaw); ``tips (8,)`` the tip
    height of each tooth (both sides alike). Each crown's labial face meets the arch at its tip's height,
    its neck set back by its forward tilt."""
    starts, ends, scale = _places(arch, teeth)
    vertical = np.array([0.0, -1.0 if down else 1.0, 0.0])
    made, places = [], []
    for side in (1.0, -1.0):
        for i, ((kind, width, depth, height), s0, s1) in enumerate(zip(teeth, starts, ends)):
            middle = side * 0.5 * (s0 + s1)
            point, tangent, normal = (v[0] for v in arch.frame(np.array([middle])))
            tilt = np.radians(TILT[kind])
            axis, across = _axes(normal, vertical, tilt)
            neck = point + tips[i] * np.array([0.0, 1.0, 0.0]) - 0.5 * depth * normal - height * axis
            local, polygons = crown(kind, width * scale * CROWN_GAP, depth, height)
            world = neck + local[:, :1] * tangent + local[:, 1:2] * across + local[:, 2:] * axis
            made.append((world, _outward(world, polygons)))
            places.append((middle, side * s0, side * s1, depth, height, float(neck @ normal - point @ normal),
                           float(neck[1]), tilt))
    return Dentition(made, _gums(arch, sorted(places), vertical, GUM_HEIGHT if down else LOWER_GUM_HEIGHT))


def _gums(arch: Arch, places, vertical: np.ndarray, gum_height: float) -> tuple[np.ndarray, list[list[int]]]:
    """A closed band swept along the arch over the necks: an inverted U in each cross-section (over the
    roots, tipped like the crowns), its margin dipping between teeth (the papillae). ``places``: per tooth
    (middle, start, end, depth, height, neck's offset along the normal, neck height, tilt), by ``middle``."""
    middle, start, end, depth, height, offset, neck, tilt = (np.array(v) for v in zip(*places))
    stations, papilla = [], []
    for i in range(len(middle)):
        u = np.linspace(0.0, 1.0, GUM_STATIONS + 1)[:-1]
        low, high = sorted((start[i], end[i]))
        stations.append(low + u * (high - low))
        papilla.append(PAPILLA * height[i] * (1.0 - np.sin(np.pi * u)) ** 1.5)
    s = np.concatenate(stations + [[max(end.max(), start.max())]])
    papilla = np.concatenate(papilla + [[PAPILLA * height[-1]]])
    along = {name: np.interp(s, middle, v) for name, v in (("depth", depth), ("offset", offset), ("neck", neck),
                                                          ("tilt", tilt))}
    half = 0.5 * along["depth"] * TOOTH_KINDS["incisor"]["depth"][2]
    # the cross-section as (outward, towards the root) pairs, from the labial margin over the ridge to the lingual
    out_factor = np.array([1, 1, 1, 0.6, 0, -0.6, -1, -1, -1])
    out_extra = np.array([GUM_MARGIN, GUM_BULGE * 0.8, GUM_BULGE, 0, 0, 0, -GUM_BULGE, -GUM_BULGE * 0.8, -GUM_MARGIN])
    up_factor = np.array([0, 0.3, 0.65, 1.0, 1.03, 1.0, 0.65, 0.3, 0])
    point, tangent, normal = arch.frame(s)
    axis, across = _axes(normal, vertical, along["tilt"])
    centre = point * [1, 0, 1] + along["offset"][:, None] * normal + along["neck"][:, None] * [0, 1, 0]
    rings = []
    for o_f, o_e, u_f in zip(out_factor, out_extra, up_factor):
        outward = o_f * half + o_e
        rootward = u_f * gum_height - (1.0 - u_f) * papilla           # the margin dips between teeth
        rings.append(centre + outward[:, None] * across - rootward[:, None] * axis)
    ring = np.stack(rings, axis=1)                                    # (stations, 9, 3)
    count, per = ring.shape[:2]
    vertices = np.vstack([ring.reshape(-1, 3), ring[0].mean(axis=0), ring[-1].mean(axis=0)])
    polygons = []
    for i in range(count - 1):
        for j in range(per):
            k = (j + 1) % per
            polygons.append([i * per + j, i * per + k, (i + 1) * per + k, (i + 1) * per + j])
    first, last = len(vertices) - 2, len(vertices) - 1
    polygons += [[first, (j + 1) % per, j] for j in range(per)]
    polygons += [[last, (count - 1) * per + j, (count - 1) * per + (j + 1) % per] for j in range(per)]
    return vertices, _outward(vertices, polygons)


def _join(parts: dict[str, list[tuple[np.ndarray, list[list[int]]]]]) -> PolyMesh:
    """One PolyMesh of closed pieces, its ``groups`` naming each kind's polygons."""
    vertices, polygons, groups, offset = [], [], {}, 0
    for name, pieces in parts.items():
        first = len(polygons)
        for v, polys in pieces:
            vertices.append(v)
            polygons += [[offset + i for i in p] for p in polys]
            offset += len(v)
        groups[name] = np.arange(first, len(polygons), dtype=np.int64)
    return PolyMesh.from_polygons(np.vstack(vertices), polygons, groups=groups)


def _tongue(lower: Arch, lower_teeth, helper: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """A tongue resting on the floor of the mouth: as long as the tongue helper, as wide as the lower arch
    leaves room for, its tip below the lower incisal edge and its back rising to the molars' level."""
    front_depth = lower_teeth[0][2]
    tip_z = lower.back + lower.b - front_depth - TONGUE_TIP_CLEARANCE
    back_z = max(float(helper[:, 2].min()), TONGUE_BACK)
    tip_y = lower.tip_height(0.0) - TONGUE_DROP
    back_y = tip_y + TONGUE_RISE
    bottom = float(helper[:, 1].min())
    helper_half_width = float(np.abs(helper[:, 0]).max())
    u = np.linspace(0.0, 1.0, TONGUE_RINGS)[1:]                     # 0 is the tip (a single vertex)
    z = tip_z + u * (back_z - tip_z)
    lingual = lower.half_width_at(z) - np.interp(u, [0, 0.5, 1], [front_depth, lower_teeth[5][2],
                                                                         lower_teeth[7][2]])
    width = np.minimum(lingual - TONGUE_CLEARANCE, helper_half_width)
    rounding = np.sqrt(1.0 - (1.0 - np.minimum(u / 0.3, 1.0)) ** 2)   # a round tip over the front 30%
    width = width * rounding
    top = tip_y + (back_y - tip_y) * np.sqrt(u)
    low = np.maximum(bottom, top - (0.07 + 0.1 * u))                   # thin at the tip, deeper at the root
    mid, half_height = 0.5 * (top + low), 0.5 * (top - low) * (0.5 + 0.5 * rounding)
    theta = np.linspace(0.0, 2 * np.pi, TONGUE_SEGMENTS, endpoint=False)
    across, up = _power(np.cos(theta), 2 / 2.6), _power(np.sin(theta), 2 / 2.6)
    groove = 0.008 * np.exp(-(across / 0.3) ** 2) * (up > 0)          # the median groove along its top
    x = width[:, None] * across[None]
    y = mid[:, None] + half_height[:, None] * up[None] - groove[None] * rounding[:, None]
    ring = np.stack([x, y, np.broadcast_to(z[:, None], x.shape)], axis=-1).reshape(-1, 3)
    tip = [[0.0, tip_y - 0.5 * (tip_y - max(bottom, tip_y - 0.07)), tip_z]]
    vertices = np.vstack([ring, tip, [[0.0, mid[-1], back_z]]])
    polygons = _tube_polygons(len(u), TONGUE_SEGMENTS, closed_ends=(len(vertices) - 2, len(vertices) - 1))
    return vertices, _outward(vertices, polygons)


@dataclass
class MouthParts:
    """The mouth's parts: the upper teeth and gums (they ride with the skull), the lower teeth and gums
    and the tongue (they ride with the jaw)."""

    upper: PolyMesh
    lower: PolyMesh
    tongue: PolyMesh
    size_scale: tuple[float, float]     # how much the measured tooth widths were scaled to fill each arch


def _tip_heights(arch: Arch, teeth, front: float, back: float) -> np.ndarray:
    """Each tooth's tip height ``(8,)``: the arch's occlusal line at its middle, moved by ``front`` for the
    incisors and canines (they overlap the other jaw's) and by ``back`` for the premolars and molars."""
    starts, ends, _ = _places(arch, teeth)
    kinds = np.array([kind for kind, *_ in teeth])
    return arch.tip_height(0.5 * (starts + ends)) + np.where(np.isin(kinds, ("incisor", "canine")), front, back)


def _fit_to_opening(tips: np.ndarray, arch: Arch, teeth, opening: np.ndarray, down: bool) -> np.ndarray:
    """Tip heights ``(8,)`` moved together (the jaw's shape kept) to the lips' slit: the upper incisal edges
    ``UPPER_SHOW`` under its upper edge (a grin or an open mouth shows them), the lower ones
    ``LOWER_CLEARANCE`` under its lower edge (behind the lower lip at rest). Only the teeth behind the
    slit's middle count: its corners close over the rest."""
    starts, ends, _ = _places(arch, teeth)
    x = np.abs(arch.frame(0.5 * (starts + ends))[0][:, 0])
    rim_x, rim_y = np.abs(opening[:, 0]), opening[:, 1]
    wanted = []
    for i in np.flatnonzero(x < SLIT_SHARE * rim_x.max()):
        near = np.abs(rim_x - x[i]) <= max(0.5 * (ends[i] - starts[i]), 0.02)
        if near.any():
            wanted.append(rim_y[near].max() - UPPER_SHOW - tips[i] if down else
                          rim_y[near].min() - LOWER_CLEARANCE - tips[i])
    if not wanted:
        return tips
    return tips + (max(0.0, max(wanted)) if down else min(0.0, min(wanted)))


def mouth_parts(upper_helper: np.ndarray, lower_helper: np.ndarray, tongue_helper: np.ndarray,
                opening: np.ndarray | None = None) -> MouthParts:
    """Teeth, gums and tongue for the mouth the three helpers ``(m, 3)`` mark (the head's frame); ``opening
    (k, 3)``, the inner lip line's points (``mouth.opening_rim``), sets the jaws' heights behind the lips.

    The helpers put both jaws' incisal edges at one place; a real bite has the lower arch inside the
    upper one (``OVERJET``, ``LOWER_INSET``) and the upper incisors over the lower ones (``OVERBITE``),
    the molars meeting on the occlusal plane between the two helpers' edges.
    """
    upper_arch = fit_arch(upper_helper, tips_low=True)
    upper_arch.a -= SIDE_INSET
    upper_arch.b -= FRONT_SETBACK
    lower_fit = fit_arch(lower_helper, tips_low=False)
    tongue_helper = _check_points(tongue_helper, "tongue helper")
    lower_arch = Arch(upper_arch.a - LOWER_INSET, upper_arch.b - OVERJET, upper_arch.back, upper_arch.n,
                      lower_fit.tip, lower_fit.root)
    front = 0.5 * (upper_arch.tip_height(0.0) + lower_fit.tip_height(0.0))
    back = 0.5 * (upper_arch.tip_height(upper_arch.length) + lower_fit.tip_height(lower_fit.length))
    upper_arch.tip = (float(front), float((back - front) / upper_arch.length))
    lower_arch.tip = (float(front), float((back - front) / lower_arch.length))
    upper_tips = _tip_heights(upper_arch, UPPER_TEETH, -0.5 * OVERBITE, -0.5 * BITE_GAP)
    lower_tips = _tip_heights(lower_arch, LOWER_TEETH, 0.5 * OVERBITE, 0.5 * BITE_GAP)
    if opening is not None:
        opening = _check_points(opening, "mouth's opening")
        upper_tips = _fit_to_opening(upper_tips, upper_arch, UPPER_TEETH, opening, down=True)
        lower_tips = _fit_to_opening(lower_tips, lower_arch, LOWER_TEETH, opening, down=False)
    upper = _jaw(upper_arch, UPPER_TEETH, True, upper_tips)
    lower = _jaw(lower_arch, LOWER_TEETH, False, lower_tips)
    tongue = _tongue(lower_arch, LOWER_TEETH, tongue_helper)
    return MouthParts(_join({"teeth": upper.teeth, "gums": [upper.gums]}),
                      _join({"teeth": lower.teeth, "gums": [lower.gums]}),
                      _join({"tongue": [tongue]}),
                      (_places(upper_arch, UPPER_TEETH)[2], _places(lower_arch, LOWER_TEETH)[2]))
