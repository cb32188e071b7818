"""The built-in templates, drawn by code on the canonical face (1024x1024, see canonical.py).

- ``kumadori`` (angry): Kabuki sujiguma — crimson brush strokes flaring from the brows, eyes and mouth,
  black eyeliner swept to the temples.
- ``tears`` (sad): a Pierrot's indigo brows raised at the inner ends, tear streaks with drops.
- ``blush`` (happy): soft rose cheeks, a warm nose tip and little gold sparkles by the eyes.
- ``eye rings`` (surprised): bold dark rings round wide eyes, a bright outer ring, arched brows and
  startle lines.

Every stroke is placed from the canonical landmark positions, so the art follows the face it was
drawn for; alignment (align.py) then moves those landmarks onto any avatar's UVs.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .canonical import CANVAS, canonical_points
from .template import Template

SIDES = (
    dict(eye_out=33, eye_in=133, eye_top=159, eye_bot=145, brow_out=46, brow_mid=105, brow_in=107, cheek=50,
         cheek_hi=117, cheek_low=205, temple=234, forehead=54, forehead_in=67, upper=162, mouth=61, jaw=172,
         jaw_low=150, chin_side=176, nostril=98),
    dict(eye_out=263, eye_in=362, eye_top=386, eye_bot=374, brow_out=276, brow_mid=334, brow_in=336, cheek=280,
         cheek_hi=346, cheek_low=425, temple=454, forehead=284, forehead_in=297, upper=389, mouth=291, jaw=397,
         jaw_low=379, chin_side=400, nostril=327),
)

#: feature points every built-in template carries (brows, eyes, nose, lips, cheeks, face oval)
FEATURE_LANDMARKS = (46, 105, 107, 276, 334, 336, 33, 133, 159, 145, 263, 362, 386, 374, 168, 6, 4, 1, 98, 327,
                     61, 0, 291, 17, 50, 280, 205, 425, 10, 297, 284, 389, 454, 361, 397, 379, 400, 152, 176,
                     150, 172, 132, 234, 162, 54, 67)


class Painter:
    """Straight-alpha RGBA built by 'over' compositing of anti-aliased coverage masks."""

    SUB = 4                                      # sub-pixel factor of cv2's fixed-point polygons

    def __init__(self, size: int = CANVAS):
        self.size = size
        self.premultiplied = np.zeros((size, size, 3), np.float32)
        self.alpha = np.zeros((size, size), np.float32)

    def mask(self) -> np.ndarray:
        return np.zeros((self.size, self.size), np.float32)

    def polygon(self, mask: np.ndarray, points: np.ndarray, value: float = 1.0) -> np.ndarray:
        import cv2

        pts = np.round(np.asarray(points) * self.SUB).astype(np.int32)
        cv2.fillPoly(mask, [pts], value, lineType=cv2.LINE_AA, shift=2)
        return mask

    def over(self, coverage: np.ndarray, rgb, opacity: float = 1.0, blur: float = 0.0) -> None:
        import cv2

        cov = np.clip(coverage, 0.0, 1.0) * opacity
        if blur > 0:
            cov = cv2.GaussianBlur(cov, (0, 0), blur)
        colour = np.asarray(rgb, np.float32) / 255.0
        self.premultiplied = colour * cov[..., None] + self.premultiplied * (1 - cov[..., None])
        self.alpha = cov + self.alpha * (1 - cov)

    def rgba(self) -> np.ndarray:
        a = self.alpha[..., None]
        rgb = np.where(a > 1e-4, self.premultiplied / np.maximum(a, 1e-4), 0.0)
        return np.round(np.clip(np.concatenate([rgb, a], axis=2), 0, 1) * 255).astype(np.uint8)


def bezier(control, n: int = 96) -> np.ndarray:
    """(n, 2) points on the Bezier curve of ``control`` (k, 2), by de Casteljau."""
    pts = np.asarray(control, np.float64)
    t = np.linspace(0.0, 1.0, n)[:, None, None]
    work = np.broadcast_to(pts, (n, *pts.shape)).copy()
    while work.shape[1] > 1:
        work = (1 - t) * work[:, :-1] + t * work[:, 1:]
    return work[:, 0]


def brush(painter: Painter, control, width: float, rgb, taper=(0.15, 1.0), opacity=1.0, blur=1.0,
          wobble: float = 0.0, seed: int = 0) -> None:
    """A tapered brush stroke along a Bezier curve: thin at the ends, ``width`` px at its widest.

    ``taper`` (a, b): the width grows as sin(pi t)^a and leans towards the start (b < 1) or the end (b > 1).
    """
    path = bezier(control)
    t = np.linspace(0.0, 1.0, len(path))
    skew = t ** taper[1]
    profile = np.sin(np.pi * np.clip(skew, 1e-3, 1 - 1e-3)) ** taper[0]
    if wobble:
        rng = np.random.default_rng(seed)
        profile *= 1 + wobble * np.convolve(rng.normal(size=len(t) + 8), np.ones(9) / 9, "valid")
    tangent = np.gradient(path, axis=0)
    length = np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], 1) / length
    half = (width / 2 * profile)[:, None]
    outline = np.concatenate([path + normal * half, (path - normal * half)[::-1]])
    painter.over(painter.polygon(painter.mask(), outline), rgb, opacity, blur)


def _pt(landmark: int) -> np.ndarray:
    return canonical_points()[landmark]


def _lerp(a, b, t: float) -> np.ndarray:
    return np.asarray(a) + (np.asarray(b) - np.asarray(a)) * t


def _sides():
    """Per side: named canonical points, and +1 / -1 for 'outward' in x."""
    centre = _pt(168)[0]
    for side in SIDES:
        named = {k: _pt(v) for k, v in side.items()}
        yield named, np.sign(named["eye_out"][0] - centre)


def _eye_scale() -> float:
    return float(np.linalg.norm(_pt(33) - _pt(133)))          # one eye's width, ~145 px


# -- the four templates ---------------------------------------------------------------------------
CRIMSON, DEEP_RED, INK = (205, 22, 34), (150, 10, 24), (22, 12, 16)


def draw_kumadori() -> np.ndarray:
    """Anger: sujiguma strokes in crimson with black eyeliner."""
    p, e = Painter(), _eye_scale()
    for s, out in _sides():
        up = np.array([0.0, -1.0])
        side = np.array([out, 0.0])
        # flame over the brow: from the inner brow, up and out towards the forehead's side
        start = s["brow_in"] + up * 0.05 * e
        brush(p, [start, s["brow_mid"] + up * 0.55 * e, s["forehead"] + up * 0.35 * e + side * 0.05 * e],
              0.42 * e, CRIMSON, taper=(0.55, 0.7), wobble=0.08, seed=1)
        brush(p, [s["brow_in"] + up * 0.45 * e - side * 0.05 * e, s["brow_mid"] + up * 1.0 * e,
                  s["forehead_in"] + side * 0.55 * e + up * 0.45 * e], 0.22 * e, DEEP_RED, taper=(0.6, 0.6), seed=2)
        # mehari: red over the upper lid swept up past the outer corner to the temple
        brush(p, [s["eye_in"] + up * 0.06 * e, s["eye_top"] + up * 0.32 * e,
                  s["eye_out"] + up * 0.2 * e + side * 0.15 * e,
                  _lerp(s["eye_out"], s["temple"], 0.75) + up * 0.75 * e],
              0.3 * e, CRIMSON, taper=(0.45, 0.8), wobble=0.06, seed=3)
        brush(p, [s["eye_in"] + up * 0.02 * e, s["eye_top"] + up * 0.1 * e,
                  s["eye_out"] + side * 0.1 * e, _lerp(s["eye_out"], s["temple"], 0.6) + up * 0.42 * e],
              0.085 * e, INK, taper=(0.35, 0.9), blur=0.8)
        # under the eye: a stroke along the cheekbone, flaring down and out
        brush(p, [s["eye_bot"] + np.array([0, 0.3 * e]), s["cheek_hi"] + up * 0.05 * e,
                  _lerp(s["cheek"], s["jaw"], 0.55) + side * 0.1 * e], 0.26 * e, CRIMSON, taper=(0.6, 1.3), seed=4)
        # the frown: from the mouth corner down to the jaw
        brush(p, [s["mouth"] + side * 0.06 * e, s["mouth"] + side * 0.28 * e + np.array([0, 0.45 * e]),
                  _lerp(s["jaw_low"], s["chin_side"], 0.4)], 0.2 * e, DEEP_RED, taper=(0.55, 0.8), seed=5)
    # the angry crease between the brows, rising to the forehead's centre
    brush(p, [_pt(168) + np.array([0, 0.1 * e]), _lerp(_pt(168), _pt(10), 0.55), _pt(10) + np.array([0, 0.25 * e])],
          0.22 * e, DEEP_RED, taper=(0.7, 0.9), seed=6)
    return p.rgba()


INDIGO, TEAR_BLUE, TEAR_LIGHT = (38, 40, 112), (52, 96, 190), (150, 196, 240)


def draw_tears() -> np.ndarray:
    """Sadness: raised inner brows and tear streaks with drops."""
    import cv2

    p, e = Painter(), _eye_scale()
    for s, out in _sides():
        side = np.array([out, 0.0])
        down = np.array([0.0, 1.0])
        # sad brows: a thin indigo arc over the eye, its inner end high
        brush(p, [s["eye_in"] - down * 0.75 * e - side * 0.05 * e, s["eye_top"] - down * 0.65 * e,
                  s["eye_out"] - down * 0.15 * e + side * 0.2 * e], 0.1 * e, INDIGO, taper=(0.4, 1.4), blur=0.8)
        # lower-lid line that droops at the outer corner
        brush(p, [s["eye_in"] + down * 0.08 * e, s["eye_bot"] + down * 0.16 * e,
                  s["eye_out"] + down * 0.3 * e + side * 0.12 * e], 0.07 * e, INDIGO, taper=(0.4, 1.0), blur=0.7)
        # tear streaks down the cheek, each ending in a drop
        for k, (fx, length, width) in enumerate(((0.35, 1.55, 0.1), (0.62, 1.05, 0.075), (0.15, 0.7, 0.06))):
            top = _lerp(s["eye_in"], s["eye_out"], fx) + down * 0.25 * e
            bend = side * (0.08 + 0.05 * k) * e
            end = top + down * length * e + bend
            brush(p, [top, top + down * 0.5 * length * e - bend * 0.5, end], width * e, TEAR_BLUE,
                  taper=(0.5, 1.6), opacity=0.9, blur=1.0, wobble=0.1, seed=10 + k)
            drop = p.mask()
            r = (0.12 + 0.04 * (2 - k)) * e * 0.8
            tip = end - down * r * 1.2
            cv2.circle(drop, tuple(np.round(end * 4).astype(int)), int(r * 4), 1.0, -1, cv2.LINE_AA, shift=2)
            p.polygon(drop, [tip, end + side * r * 0.98, end - side * r * 0.98])
            p.over(drop, TEAR_BLUE, 0.95, 0.8)
            shine = p.mask()
            cv2.circle(shine, tuple(np.round((end - side * r * 0.35 - down * r * 0.3) * 4).astype(int)),
                       int(r * 0.3 * 4), 1.0, -1, cv2.LINE_AA, shift=2)
            p.over(shine, TEAR_LIGHT, 0.9, 0.6)
    # a faint cold wash under the eyes
    wash = p.mask()
    for s, _ in _sides():
        centre = s["eye_bot"] + np.array([0, 0.35 * _eye_scale()])
        cv2.ellipse(wash, tuple(np.round(centre).astype(int)), (int(0.6 * e), int(0.3 * e)), 0, 0, 360, 1.0, -1)
    p.over(cv2.GaussianBlur(wash, (0, 0), 0.2 * e), TEAR_BLUE, 0.22)
    # keep the streaks on top of the wash
    return p.rgba()


ROSE, WARM, GOLD, WHITE = (232, 84, 112), (236, 120, 110), (255, 206, 84), (255, 250, 236)


def _sparkle(p: Painter, centre, radius: float, rgb, opacity=1.0) -> None:
    """A four-pointed star."""
    c = np.asarray(centre, np.float64)
    angles = np.arange(8) * np.pi / 4
    radii = np.where(np.arange(8) % 2 == 0, radius, radius * 0.22)
    star = c + np.stack([np.sin(angles), -np.cos(angles)], 1) * radii[:, None]
    p.over(p.polygon(p.mask(), star), rgb, opacity, 0.7)


def draw_blush() -> np.ndarray:
    """Happiness: rosy cheeks, a warm nose tip and sparkles by the outer eye corners."""
    import cv2

    p, e = Painter(), _eye_scale()
    for s, out in _sides():
        side = np.array([out, 0.0])
        cheek = _lerp(s["cheek"], s["cheek_hi"], 0.5) + side * 0.05 * e + np.array([0, 0.1 * e])
        blush = p.mask()
        cv2.ellipse(blush, tuple(np.round(cheek).astype(int)), (int(0.62 * e), int(0.42 * e)),
                    -12 * out, 0, 360, 1.0, -1, cv2.LINE_AA)
        p.over(cv2.GaussianBlur(blush, (0, 0), 0.22 * e), ROSE, 0.75)
        # three little hatch strokes on the blush, a manga touch
        for k in range(3):
            a = cheek + np.array([(k - 1) * 0.22 * e, -0.12 * e])
            brush(p, [a, a + np.array([-0.1 * e, 0.22 * e])], 0.05 * e, (214, 60, 92), taper=(0.5, 1.0),
                  opacity=0.8, blur=0.6)
        corner = s["eye_out"] + side * 0.45 * e
        _sparkle(p, corner - np.array([0, 0.35 * e]), 0.3 * e, GOLD)
        _sparkle(p, corner - np.array([0, 0.35 * e]), 0.14 * e, WHITE)
        _sparkle(p, corner + side * 0.2 * e + np.array([0, 0.15 * e]), 0.16 * e, GOLD, 0.95)
        _sparkle(p, s["brow_out"] + side * 0.1 * e - np.array([0, 0.3 * e]), 0.11 * e, WHITE, 0.9)
    nose = p.mask()
    tip = _pt(1)
    cv2.circle(nose, tuple(np.round(tip).astype(int)), int(0.22 * e), 1.0, -1, cv2.LINE_AA)
    p.over(cv2.GaussianBlur(nose, (0, 0), 0.12 * e), WARM, 0.55)
    return p.rgba()


RING, RING_OUTER, VIOLET = (18, 14, 30), (255, 190, 40), (92, 40, 150)


def draw_eye_rings() -> np.ndarray:
    """Surprise: bold dark rings round the eyes, a bright outer ring, arched brows and startle lines."""
    import cv2

    p, e = Painter(), _eye_scale()
    for s, out in _sides():
        centre = (s["eye_in"] + s["eye_out"] + s["eye_top"] + s["eye_bot"]) / 4
        outer = p.mask()
        inner = p.mask()
        axes_outer = (int(0.82 * e), int(0.66 * e))
        axes_ring = (int(0.7 * e), int(0.54 * e))
        axes_hole = (int(0.56 * e), int(0.38 * e))
        c = tuple(np.round(centre).astype(int))
        cv2.ellipse(outer, c, axes_outer, 0, 0, 360, 1.0, -1, cv2.LINE_AA)
        cv2.ellipse(outer, c, axes_ring, 0, 0, 360, 0.0, -1, cv2.LINE_AA)
        cv2.ellipse(inner, c, axes_ring, 0, 0, 360, 1.0, -1, cv2.LINE_AA)
        cv2.ellipse(inner, c, axes_hole, 0, 0, 360, 0.0, -1, cv2.LINE_AA)
        p.over(outer, RING_OUTER, 0.95, 1.0)
        p.over(inner, RING, 1.0, 1.0)
        # arched brows, high over the rings
        brush(p, [s["brow_in"] + np.array([0, -0.15 * e]), centre + np.array([0, -1.25 * e]),
                  s["brow_out"] + np.array([out * 0.2 * e, -0.2 * e])], 0.16 * e, VIOLET, taper=(0.45, 1.0))
        # startle lines radiating from the ring's upper outer side
        for k, angle in enumerate((-70, -40, -10)):
            direction = np.array([out * np.cos(np.radians(angle)), np.sin(np.radians(angle))])
            a = centre + direction * np.array([0.95 * e, 0.8 * e])
            brush(p, [a, a + direction * 0.35 * e], 0.07 * e, RING, taper=(0.4, 0.8), blur=0.7)
    return p.rgba()


BUILTIN_DRAWINGS = {"kumadori": ("angry", draw_kumadori), "tears": ("sad", draw_tears),
                    "blush": ("happy", draw_blush), "eye rings": ("surprised", draw_eye_rings)}

#: the built-in template chosen for each emotion by default
DEFAULT_FOR_EMOTION = {emotion: name for name, (emotion, _) in BUILTIN_DRAWINGS.items()}


@lru_cache(maxsize=None)
def _drawn(name: str) -> np.ndarray:
    image = BUILTIN_DRAWINGS[name][1]()
    image.setflags(write=False)
    return image


def builtin_template(name: str) -> Template:
    """The built-in template ``name`` (one of BUILTIN_DRAWINGS) with its canonical feature points."""
    from ..errors import InvalidInputError

    if name not in BUILTIN_DRAWINGS:
        raise InvalidInputError(f"no built-in template '{name}': choose one of {', '.join(BUILTIN_DRAWINGS)}")
    points = canonical_points()
    return Template(name, _drawn(name), {lm: points[lm] for lm in FEATURE_LANDMARKS}, BUILTIN_DRAWINGS[name][0])
