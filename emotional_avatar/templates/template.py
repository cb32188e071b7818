"""A template: an RGBA image (alpha = paint) and its feature points (FaceMesh landmark -> pixel).

User templates are a PNG (or any RGBA image OpenCV reads) plus a small JSON::

    {"format": "emotional_avatar.template", "version": 1, "emotion": "angry",
     "points": {"33": [282.7, 372.6], "263": [744.7, 363.0], "1": [515.8, 600.9], ...}}

Keys are FaceMesh v1 landmark indices among the 100 handle landmarks; values are (x, y) pixels with
x to the right and y down. At least MIN_POINTS points, not all on one line.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..animation import EXPRESSIONS
from ..errors import InvalidInputError
from ..files import read_json, write_bytes, write_text
from ..handles.layout import HANDLE_LANDMARKS

FORMAT = "emotional_avatar.template"
VERSION = 1
MIN_POINTS = 6


@dataclass
class Template:
    """``image`` (h, w, 4) uint8 RGBA, straight alpha; ``points`` landmark -> (x, y) px in that image."""

    name: str
    image: np.ndarray
    points: dict[int, np.ndarray]
    emotion: str | None = None

    def __post_init__(self):
        validate_image(self.image, self.name)
        self.points = validate_points(self.points, self.image.shape, self.name)

    @property
    def landmarks(self) -> np.ndarray:
        """(k,) int64 landmark indices, in HANDLE_LANDMARKS order."""
        return np.array([lm for lm in HANDLE_LANDMARKS if int(lm) in self.points], dtype=np.int64)

    def pixels(self, landmarks) -> np.ndarray:
        """(k, 2) float64 pixel positions of ``landmarks``."""
        return np.array([self.points[int(lm)] for lm in landmarks], dtype=np.float64)

    def points_json(self) -> str:
        return json.dumps({"format": FORMAT, "version": VERSION, "emotion": self.emotion,
                           "points": {str(int(k)): [round(float(x), 3), round(float(y), 3)]
                                      for k, (x, y) in self.points.items()}})


def validate_image(image, name: str) -> None:
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 4:
        raise InvalidInputError(f"template '{name}' must be an RGBA image (with alpha where the paint is), "
                                f"got shape {image.shape}")
    if image.dtype != np.uint8:
        raise InvalidInputError(f"template '{name}' must be 8-bit RGBA, got {image.dtype}")
    if min(image.shape[:2]) < 16:
        raise InvalidInputError(f"template '{name}' is too small ({image.shape[1]}x{image.shape[0]} px)")
    if not image[..., 3].any():
        raise InvalidInputError(f"template '{name}' is fully transparent: its alpha must mark the paint")


def validate_points(points, shape, name: str) -> dict[int, np.ndarray]:
    """Landmark -> (x, y) with keys among the handle landmarks and values inside the image."""
    if not isinstance(points, dict):
        raise InvalidInputError(f"template '{name}': points must map landmark indices to [x, y]")
    allowed = set(HANDLE_LANDMARKS.tolist())
    out: dict[int, np.ndarray] = {}
    h, w = shape[:2]
    for key, value in points.items():
        try:
            landmark = int(key)
            xy = np.asarray(value, dtype=np.float64).reshape(2)
        except (TypeError, ValueError):
            raise InvalidInputError(f"template '{name}': point {key!r} is not 'landmark index': [x, y]") from None
        if landmark not in allowed:
            raise InvalidInputError(f"template '{name}': landmark {landmark} is not one of the 100 handle landmarks")
        if not np.all(np.isfinite(xy)) or not (0 <= xy[0] <= w and 0 <= xy[1] <= h):
            raise InvalidInputError(f"template '{name}': point {landmark} at {xy.tolist()} lies outside the "
                                    f"{w}x{h} image")
        out[landmark] = xy
    if len(out) < MIN_POINTS:
        raise InvalidInputError(f"template '{name}' has {len(out)} feature points; at least {MIN_POINTS} are needed")
    xy = np.array(list(out.values()))
    spread = np.linalg.svd(xy - xy.mean(0), compute_uv=False)
    if spread[-1] < 1e-3 * max(spread[0], 1e-9):
        raise InvalidInputError(f"template '{name}': the feature points lie on one line")
    return out


def load_user_template(image_path, points_path=None, name: str | None = None) -> Template:
    """Read a user template: RGBA image + points JSON (default: the image's path with ``.json``)."""
    import cv2

    image_path = Path(image_path)
    points_path = Path(points_path) if points_path else image_path.with_suffix(".json")
    name = name or image_path.stem
    if not image_path.is_file():
        raise InvalidInputError(f"template image not found: {image_path}")
    image = cv2.imread(str(image_path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise InvalidInputError(f"template image is not readable: {image_path}")
    if image.ndim != 3 or image.shape[2] != 4:
        raise InvalidInputError(f"template image {image_path.name} has no alpha channel: save it as RGBA "
                                "(transparent where there is no paint)")
    if image.dtype == np.uint16:
        image = (image // 257).astype(np.uint8)
    image = np.ascontiguousarray(image[..., [2, 1, 0, 3]])              # OpenCV's BGRA -> RGBA
    if not points_path.is_file():
        raise InvalidInputError(f"template points not found: {points_path} (a JSON of landmark -> [x, y])")
    doc = read_json(points_path, "template points")
    if not isinstance(doc, dict) or doc.get("format", FORMAT) != FORMAT or doc.get("version", VERSION) != VERSION:
        raise InvalidInputError(f"template points {points_path.name} have an unknown format")
    emotion = doc.get("emotion")
    if emotion is not None and emotion not in EXPRESSIONS:
        raise InvalidInputError(f"template points {points_path.name}: emotion {emotion!r} is not one of {EXPRESSIONS}")
    return Template(name, image, doc.get("points"), emotion)


def save_template(template: Template, image_path) -> Path:
    """Write ``template`` as PNG + JSON (the format load_user_template reads), each atomically
    (``files.write_bytes``); returns the JSON path."""
    import cv2

    image_path = Path(image_path)
    ok, encoded = cv2.imencode(".png", np.ascontiguousarray(template.image[..., [2, 1, 0, 3]]))
    if not ok:
        raise InvalidInputError(f"template {template.name}: OpenCV could not encode its image")
    points_path = image_path.with_suffix(".json")
    write_bytes(image_path, encoded.tobytes(), what="template image")
    write_text(points_path, template.points_json(), what="template points")
    return points_path
