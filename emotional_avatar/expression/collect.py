"""Faces from a source (video, image, folder) for calibration: one tracker pass per source."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..capture import open_source
from ..errors import InvalidInputError
from ..landmarks.tracker import FaceTracker


@dataclass(frozen=True)
class CollectedFaces:
    """Every frame with a face: ``landmarks`` (n, 468, 3) and the network's ``appearance`` (n, 7) or None."""

    landmarks: np.ndarray
    appearance: np.ndarray | None

    def __len__(self) -> int:
        return len(self.landmarks)


def collect_faces(spec, tracker: FaceTracker, max_frames: int | None = None, appearance=None) -> CollectedFaces:
    """Landmarks (and, given an ``AppearanceModel``, the network's output) of every frame with a face in ``spec``.

    ``spec`` is a path or a camera index. A video or camera is tracked from frame to frame, as live; images
    (a folder of photos: ``ImageFolderSource.stills``) are each detected afresh, as ``analyze`` reads
    photos: they are separate pictures, and a track carried from one to the next would start each
    photo's crop where the previous face was. Raises InvalidInputError when no frame has a face.
    """
    source = open_source(spec)
    tracker.reset()
    track = tracker.process_image if getattr(source, "stills", False) else tracker.update
    found, readings = [], []
    try:
        while (frame := source.read()) is not None:
            result = track(frame.rgb)
            if result.face_found:
                found.append(result.landmarks)
                if appearance is not None:
                    readings.append(appearance.read(frame.rgb, result.landmarks).net_probabilities)
            if max_frames and len(found) >= max_frames:
                break
    finally:
        source.release()
    if not found:
        raise InvalidInputError(f"no face found in {spec}")
    return CollectedFaces(np.array(found), np.array(readings) if appearance is not None else None)
