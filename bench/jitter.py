"""Landmark jitter on the still neutral segment and lag on the smile onset, with and without One Euro smoothing.

Jitter: mean second difference of the 2D points (pixels/frame^2 magnitude) over frames 0-16 of
smile_neutral_640x360.mp4 (the man holds still), and as a fraction of the eye span. Second differences
leave out slow head drift, which is motion, not jitter. Lag: frames by which the smoothed mouth width
crosses half-way between neutral and smile after the raw one does (onset at ~frame 17-20).
The tracker as shipped (two shifted FaceMesh crops a frame, averaged) and, for comparison, one crop
(*Precise Landmarks* off) without smoothing. Deterministic: the figures go to run_all once.
"""

from __future__ import annotations

import numpy as np

import figures
from common import VIDEOS, one_thread, track_video

#: (label, figure key part, One Euro (min_cutoff, beta) or None)
SETTINGS = [("off", "raw", None), ("min_cutoff 1.0, beta 0.05 (default)", "one_euro_default", (1.0, 0.05)),
            ("min_cutoff 0.5, beta 0.05", "one_euro_mc0.5_b0.05", (0.5, 0.05)),
            ("min_cutoff 1.0, beta 0.5", "one_euro_mc1.0_b0.5", (1.0, 0.5)),
            ("min_cutoff 3.0, beta 0.05", "one_euro_mc3.0_b0.05", (3.0, 0.05))]
STILL = 17                          # frames 0-16
WHERE = (f"frames 0-{STILL - 1} of {VIDEOS[0]} (the man holds still): mean magnitude of the second difference "
         "of all 468 2D points, px/frame^2")


def jitter(series):
    return float(np.linalg.norm(np.diff(series[..., :2], n=2, axis=0), axis=-1).mean())


def crossing(width, half):
    return int(np.argmax(width > half))


def main():
    one_thread()
    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar.landmarks import indices as ix
    from emotional_avatar.landmarks.smoothing import OneEuroFilter
    from emotional_avatar.landmarks.tracker import ONE_CROP

    marks, found, _, _ = track_video(VIDEOS[0])
    assert found.all()
    eyes = marks[:STILL, ix.RIGHT_EYE_OUTER, :2] - marks[:STILL, ix.LEFT_EYE_OUTER, :2]
    span = float(np.linalg.norm(eyes, axis=1).mean())
    width = np.linalg.norm(marks[:, ix.MOUTH_LEFT, :2] - marks[:, ix.MOUTH_RIGHT, :2], axis=1)
    half = (width[:15].mean() + width[25:60].mean()) / 2
    print(f"eye span {span:.1f} px; still segment frames 0-{STILL - 1}; smile onset crossing at frame "
          f"{crossing(width, half)}")
    figures.value("eye_span_px", span, "px", f"mean outer-eye-corner distance over frames 0-{STILL - 1} of "
                  f"{VIDEOS[0]} (two crops)")
    figures.value("smile_onset_frame", crossing(width, half), "frame", "first frame whose raw mouth width is past "
                  "half-way between the neutral (frames 0-14) and the smile (frames 25-59), two crops")
    for name, key, params in SETTINGS:
        if params is None:
            smoothed = marks
        else:
            filt = OneEuroFilter(*params)
            smoothed = np.array([filt(m, i / 30.0) for i, m in enumerate(marks)])
        j = jitter(smoothed[:STILL])
        w = np.linalg.norm(smoothed[:, ix.MOUTH_LEFT, :2] - smoothed[:, ix.MOUTH_RIGHT, :2], axis=1)
        lag = crossing(w, half) - crossing(width, half)
        print(f"{name:<38} jitter {j:.3f} px ({j / span:.4f} eye span)   lag {lag} frames ({lag / 30 * 1000:.0f} ms)")
        smoothing = "no smoothing" if params is None else f"One Euro min_cutoff {params[0]}, beta {params[1]}"
        figures.value(f"{key}_px", j, "px", f"landmark jitter, the tracker as shipped (two shifted crops "
                      f"averaged), {smoothing}; {WHERE}")
        if params is not None:
            figures.value(f"{key}_lag_frames", lag, "frames", f"{smoothing}: frames by which the smoothed mouth "
                          "width crosses half-way on the smile onset after the raw one (30 fps)")

    one, found_one, _, _ = track_video(VIDEOS[0], tracker=FaceTracker(crop_shifts=ONE_CROP))
    assert found_one.all()
    j = jitter(one[:STILL])
    print(f"{'off, one crop (Precise Landmarks off)':<38} jitter {j:.3f} px ({j / span:.4f} eye span)")
    figures.value("one_crop_raw_px", j, "px", f"landmark jitter, one FaceMesh crop a frame (Precise Landmarks "
                  f"off), no smoothing; {WHERE}")


if __name__ == "__main__":
    main()
