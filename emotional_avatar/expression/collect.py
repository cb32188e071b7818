"""Landmarks from a source (video, image, folder) for calibration: one tracker pass per source."""

from __future__ import annotations

import numpy as np

from ..capture import open_source
from ..errors import InvalidInputError
from ..landmarks.tracker import FaceTracker


def collect_landmarks(spec, tracker: FaceTracker, max_frames: int | None = None) -> np.ndarray:
    """Landmarks (n, 468, 3) of every frame with a face in ``spec`` (path or camera index).

    Every source is treated as a sequence, folders of images too (typically frames of one recording):
    the tracker follows the face from image to image and re-detects when it is not where it was. That
    keeps calibration landmarks consistent with the tracked landmarks seen live, which a fresh detection
    per image is not (its crop differs, and the points shift by ~1 px). Raises InvalidInputError when no
    frame has a face.
    """
    source = open_source(spec)
    tracker.reset()
    found = []
    try:
        while (frame := source.read()) is not None:
            result = tracker.update(frame.rgb)
            if result.face_found:
                found.append(result.landmarks)
            if max_frames and len(found) >= max_frames:
                break
    finally:
        source.release()
    if not found:
        raise InvalidInputError(f"no face found in {spec}")
    return np.array(found)
