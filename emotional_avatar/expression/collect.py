"""Landmarks from a source (video, image, folder) for calibration: one tracker pass per source."""

from __future__ import annotations

import numpy as np

from ..capture import ImageFolderSource, open_source
from ..errors import InvalidInputError
from ..landmarks.tracker import FaceTracker


def collect_landmarks(spec, tracker: FaceTracker, max_frames: int | None = None) -> np.ndarray:
    """Landmarks (n, 468, 3) of every frame with a face in ``spec`` (path or camera index).

    Videos and cameras are tracked frame to frame; images in a folder are independent stills, so each
    is detected afresh. Raises InvalidInputError when no frame has a face.
    """
    source = open_source(spec)
    stills = isinstance(source, ImageFolderSource)
    tracker.reset()
    found = []
    try:
        while (frame := source.read()) is not None:
            result = tracker.process_image(frame.rgb) if stills else tracker.update(frame.rgb)
            if result.face_found:
                found.append(result.landmarks)
            if max_frames and len(found) >= max_frames:
                break
    finally:
        source.release()
    if not found:
        raise InvalidInputError(f"no face found in {spec}")
    return np.array(found)
