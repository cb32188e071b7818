"""Recording a displacement set from footage (the paper's capture of D from neutral to peak)."""

from __future__ import annotations

import numpy as np

from ..errors import AvatarError
from ..handles.layout import HANDLE_LANDMARKS
from ..landmarks import FaceTracker
from ..landmarks import indices as ix
from ..landmarks.pose import align_to_neutral
from .defaults import SEQUENCE_FRAMES
from .displacements import DisplacementSet, from_landmarks

#: mean handle motion (fraction of the eye span) below which a clip shows no expression: a still
#: face measures about 0.01 (landmark noise, head drift), the shared smile and crying clips 0.065-0.073
MIN_PEAK_MOTION = 0.02


def _aligned_track(capture, start: float, end: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Landmarks of every face frame in [start, end], aligned to the first one: (T, 468, 3), times (T,)."""
    tracker = FaceTracker()
    frames, times = [], []
    try:
        while (frame := capture.read()) is not None:
            if frame.time < start:
                continue
            if end is not None and frame.time > end:
                break
            result = tracker.update(frame.rgb)
            if result.face_found:
                frames.append(result.landmarks)
                times.append(frame.time)
    finally:
        capture.release()
    if len(frames) < 2:
        raise AvatarError(f"a face was found in {len(frames)} frames of the clip: need at least 2 "
                          "(neutral first, then the expression)")
    neutral = frames[0]
    return np.array([align_to_neutral(f, neutral)[0] for f in frames]), np.array(times)


def record_expression(capture, expression: str, start: float = 0.0, end: float | None = None,
                      description: str = "recorded") -> tuple[DisplacementSet, dict]:
    """Track ``capture`` between ``start`` and ``end`` seconds and make ``expression``'s set.

    The first face is the neutral; the frame whose handles moved most from it is the peak; the run
    from neutral to peak is resampled to SEQUENCE_FRAMES frames (linear in time).
    """
    aligned, times = _aligned_track(capture, start, end)
    handles = aligned[:, HANDLE_LANDMARKS]
    motion = np.linalg.norm(handles - handles[0], axis=2).mean(axis=1)
    peak = int(motion.argmax())
    eye_span = float(np.linalg.norm(aligned[0, ix.RIGHT_EYE_OUTER] - aligned[0, ix.LEFT_EYE_OUTER]))
    if peak == 0 or motion[peak] < MIN_PEAK_MOTION * eye_span:
        raise AvatarError("the face hardly moves in the clip: start it at a neutral face and "
                          "end it at the expression's peak")
    sample_times = np.linspace(times[0], times[peak], SEQUENCE_FRAMES)
    index = np.clip(np.searchsorted(times, sample_times), 0, peak)
    recorded = from_landmarks(expression, aligned[index],
                              f"{description}, {times[0]:.2f}-{times[peak]:.2f} s")
    report = {"frames": len(times), "peak_time": float(times[peak]), "peak_motion": float(motion[peak] / eye_span)}
    return recorded, report
