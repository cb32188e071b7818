"""Face-visibility confidence (emotional_avatar/landmarks/visibility.py) on real and synthetic occlusions.

    python bench/occlusion.py            # videos + photos + synthetic occluders (~40 s on the shared machine)
    python bench/occlusion.py --videos   # the two videos only

Printed:
- sad_to_happy (a hand over the face in frames 64-227; bench/labels/video_segments.csv): per-segment median
  confidence and share flagged (confidence < LOW_VISIBILITY), the share of occluded and of unoccluded frames
  flagged, ROC AUC of the confidence (occluded vs unoccluded, transition frames left out);
- smile_neutral (no occlusion): the false-flag rate;
- per-frame cost of ``VisibilityEstimator.update`` (median, p95) at 640x360 on one core;
- photos (one frame each, so only the absolute floor applies; labels bench/labels/photo_occlusion.csv): the
  share of unoccluded photos flagged, which occluded photos are flagged, AUC;
- synthetic occluders drawn on smile_neutral frames 20-55 (the tracker re-run on the altered frames): share of
  occluded and of clean frames flagged per occluder. Held-out in the sense that the constants were not
  adjusted on these; they are drawings, not hands.
"""

from __future__ import annotations

import argparse
import csv
import time

import numpy as np

import figures
from common import ROOT, SHARED, VIDEOS, one_thread, segment_labels

PHOTO_LABELS = ROOT / "bench" / "labels" / "photo_occlusion.csv"
SYNTHETIC_FRAMES = (20, 56)          # [first, last) frames of smile_neutral that get an occluder


def auc(visible_scores, occluded_scores) -> float:
    """P(a visible frame scores higher than an occluded one), ties counted half (Mann-Whitney)."""
    from scipy.stats import rankdata

    a, b = np.asarray(visible_scores, float), np.asarray(occluded_scores, float)
    ranks = rankdata(np.r_[a, b])
    return float((ranks[:len(a)].sum() - len(a) * (len(a) + 1) / 2) / (len(a) * len(b)))


def run(frames, tracker, estimator):
    """Track and estimate every frame: (confidence (n,), scores (n,), estimator milliseconds (n,))."""
    tracker.reset()
    estimator.reset()
    conf, score, ms = [], [], []
    for rgb in frames:
        result = tracker.update(rgb)
        t0 = time.perf_counter()
        c = estimator.update(rgb, result.landmarks if result.face_found else None)
        ms.append((time.perf_counter() - t0) * 1e3)
        conf.append(c)
        score.append(estimator.last.score)
    return np.array(conf), np.array(score), np.array(ms)


def video_frames(video):
    from emotional_avatar.capture import VideoSource

    return [f.rgb for f in VideoSource(SHARED / "video" / video)]


def videos(tracker, estimator, low):
    rows = [r for r in csv.DictReader(line for line in (ROOT / "bench/labels/video_segments.csv").open()
                                      if not line.startswith("#"))]
    costs = []
    results = {}
    for video in VIDEOS:
        conf, _, ms = run(video_frames(video), tracker, estimator)
        costs.append(ms)
        results[video] = conf
        labels, occluded = segment_labels(video)
        print(f"\n{video}: {len(conf)} frames")
        print(f"  {'frames':>9}  {'label':<10} {'hand':>4}  {'median conf':>11}  {'flagged':>7}")
        for r in rows:
            if r["video"] != video:
                continue
            seg = conf[int(r["first"]):int(r["last"]) + 1]
            print(f"  {r['first']:>4}-{r['last']:<4}  {r['label']:<10} {r['occluded']:>4}  {np.median(seg):11.3f}  "
                  f"{np.mean(seg < low):7.3f}")
        free = (labels != "transition") & ~occluded
        if occluded.any():
            figures.value("hand_frames_flagged", np.mean(conf[occluded] < low), "share", f"frames of {video} with a "
                          "hand over the face (bench/labels/video_segments.csv) flagged low-visibility")
            figures.value("free_frames_flagged_sad", np.mean(conf[free] < low), "share", f"frames of {video} "
                          "without a hand flagged (transitions left out)")
            print(f"  occluded frames flagged {np.mean(conf[occluded] < low):.3f} ({occluded.sum()}), "
                  f"unoccluded flagged {np.mean(conf[free] < low):.3f} ({free.sum()}; transitions left out), "
                  f"ROC AUC {auc(conf[free], conf[occluded]):.3f}")
        else:
            figures.value("free_frames_flagged_smile", np.mean(conf[free] < low), "share",
                          f"frames of {video} (no occlusion) flagged")
            print(f"  false flags {np.mean(conf[free] < low):.3f} of {free.sum()} frames (no occlusion in this video)")
    ms = np.concatenate(costs)
    figures.samples("update_ms", ms, "ms", "VisibilityEstimator.update per frame at 640x360 (warp to the template, "
                    "band-pass, mirror correlation), both videos")
    print(f"\nper-frame cost of VisibilityEstimator.update at 640x360, one core: median {np.median(ms):.2f} ms, "
          f"p95 {np.percentile(ms, 95):.2f} ms ({len(ms)} frames)")
    return results


def photos(tracker, estimator, low):
    from emotional_avatar.capture.images import read_rgb

    labels = {r["image"]: r["occlusion"] for r in csv.DictReader(
        line for line in PHOTO_LABELS.open() if not line.startswith("#"))}
    folder = SHARED / "faces" / "labelled"
    paths = sorted(folder.glob("*/*.jpg")) + sorted((folder / "muxspace" / "images").glob("*.jpg"))
    conf, kind, names = [], [], []
    for path in paths:
        rgb = read_rgb(path)
        result = tracker.process_image(rgb)
        if not result.face_found:
            continue
        estimator.reset()
        conf.append(estimator.update(rgb, result.landmarks))
        kind.append(labels.get(path.name, "free"))
        names.append(path.name)
    conf, kind = np.array(conf), np.array(kind)
    free, occ = kind == "free", kind == "occluded"
    print(f"\nphotos (one frame each: absolute floor only): {len(conf)} with a face, {occ.sum()} with a hand or "
          f"object over the face, {np.sum(kind == 'ambiguous')} ambiguous (left out)")
    print(f"  unoccluded photos flagged {np.mean(conf[free] < low):.3f} ({free.sum()}), occluded flagged "
          f"{np.mean(conf[occ] < low):.3f}, ROC AUC {auc(conf[free], conf[occ]):.3f}")
    for name, c in sorted(zip(np.array(names)[occ], conf[occ]), key=lambda x: x[1]):
        print(f"    {name:<34} confidence {c:.3f}{'  flagged' if c < low else ''}")


# -- synthetic occluders ---------------------------------------------------------------------------------
def _face_frame(landmarks):
    """Origin (between the eye centres), the eye-span vector and the downward face axis, image pixels."""
    from emotional_avatar.landmarks import indices as ix

    right = landmarks[[ix.RIGHT_EYE_OUTER, ix.RIGHT_EYE_INNER], :2].mean(axis=0)
    left = landmarks[[ix.LEFT_EYE_OUTER, ix.LEFT_EYE_INNER], :2].mean(axis=0)
    e = left - right
    return (right + left) / 2, e, np.array([-e[1], e[0]])


def _skin(rgb, landmarks):
    o, e, d = _face_frame(landmarks)
    pts = [o + u * e + v * d for u in np.linspace(-0.3, 0.3, 5) for v in np.linspace(-0.6, -0.35, 4)]
    return np.mean([rgb[int(p[1]), int(p[0])] for p in pts], axis=0)


def _draw(rgb, landmarks, kind):
    """One occluder drawn on a copy of ``rgb``, placed with the clean frame's landmarks."""
    import cv2

    o, e, d = _face_frame(landmarks)
    span = float(np.linalg.norm(e))
    to_px = lambda u, v: tuple(int(round(c)) for c in o + u * e + v * d)   # noqa: E731
    out = rgb.astype(np.float32)
    layer = np.zeros_like(out)
    mask = np.zeros(rgb.shape[:2], np.float32)
    skin = _skin(rgb, landmarks)

    def finger(a, b, width, colour):
        t = max(2, int(width * span))
        cv2.line(layer, to_px(*a), to_px(*b), tuple(float(c) * 0.80 for c in colour), t, cv2.LINE_AA)
        cv2.line(layer, to_px(*a), to_px(*b), tuple(float(c) * 1.05 for c in colour), max(1, int(t * 0.55)),
                 cv2.LINE_AA)
        cv2.line(mask, to_px(*a), to_px(*b), 1.0, t, cv2.LINE_AA)

    if kind == "hand":              # four fingers from the lower left, slanting up over the mouth and a cheek
        for k in range(4):
            shift = 0.23 * k
            finger((-1.3 + shift * 0.5, 1.6 - shift), (0.25 + shift * 0.5, 0.75 - shift * 0.6), 0.21, skin)
    elif kind == "finger":          # one finger across the lips, from the image's left
        finger((-1.4, 1.15), (0.35, 1.02), 0.20, skin)
    elif kind == "palm":            # the heel of a hand over mouth and chin, from the left, two creases
        cv2.ellipse(layer, to_px(-0.35, 1.15), (int(0.75 * span), int(0.5 * span)),
                    float(np.degrees(np.arctan2(e[1], e[0]))) - 15, 0, 360, tuple(float(c) for c in skin), -1,
                    cv2.LINE_AA)
        cv2.ellipse(mask, to_px(-0.35, 1.15), (int(0.75 * span), int(0.5 * span)),
                    float(np.degrees(np.arctan2(e[1], e[0]))) - 15, 0, 360, 1.0, -1, cv2.LINE_AA)
        for a, b in (((-0.8, 1.0), (0.1, 0.95)), ((-0.7, 1.3), (0.0, 1.2))):
            cv2.line(layer, to_px(*a), to_px(*b), tuple(float(c) * 0.75 for c in skin), max(1, int(0.03 * span)),
                     cv2.LINE_AA)
    elif kind == "microphone":      # a dark mesh ball in front of the mouth and its handle
        centre, radius = to_px(0.15, 1.05), int(0.32 * span)
        cv2.circle(layer, centre, radius, (45.0, 45.0, 50.0), -1, cv2.LINE_AA)
        cv2.circle(mask, centre, radius, 1.0, -1, cv2.LINE_AA)
        for k in range(-3, 4):
            cv2.line(layer, to_px(0.15 + 0.09 * k, 0.75), to_px(0.15 + 0.09 * k, 1.35), (90.0, 90.0, 95.0), 1)
            cv2.line(layer, to_px(-0.15, 1.05 + 0.09 * k), to_px(0.45, 1.05 + 0.09 * k), (90.0, 90.0, 95.0), 1)
        layer *= mask[..., None]                                 # the grid only on the ball
        cv2.line(layer, to_px(0.2, 1.3), to_px(0.5, 2.3), (30.0, 30.0, 30.0), int(0.16 * span))
        cv2.line(mask, to_px(0.2, 1.3), to_px(0.5, 2.3), 1.0, int(0.16 * span))
    elif kind == "centred card":    # a plain card centred on the mouth: symmetric, the method's blind spot
        corners = np.array([to_px(-0.55, 0.75), to_px(0.55, 0.75), to_px(0.55, 1.45), to_px(-0.55, 1.45)])
        cv2.fillConvexPoly(layer, corners, (200.0, 200.0, 205.0), cv2.LINE_AA)
        cv2.fillConvexPoly(mask, corners, 1.0, cv2.LINE_AA)
    mask = cv2.GaussianBlur(mask, (0, 0), 0.8)[..., None]       # soft edges, as a camera sees them
    layer = cv2.GaussianBlur(layer, (0, 0), 0.8)
    return np.clip(out * (1 - mask) + layer, 0, 255).astype(np.uint8)


SYNTHETIC = ("hand", "finger", "palm", "microphone", "centred card")


def synthetic_frames(frames, clean_landmarks, kind):
    first, last = SYNTHETIC_FRAMES
    return [(_draw(f, m, kind) if first <= i < last else f) for i, (f, m) in enumerate(zip(frames, clean_landmarks))]


def synthetic(tracker, estimator, low, save=None):
    import cv2

    frames = video_frames(VIDEOS[0])
    tracker.reset()
    clean = [tracker.update(f).landmarks for f in frames]
    first, last = SYNTHETIC_FRAMES
    hit = np.zeros(len(frames), bool)
    hit[first:last] = True
    print(f"\nsynthetic occluders on {VIDEOS[0]} frames {first}-{last - 1} (tracker re-run on the altered frames)")
    sheet = []
    for kind in SYNTHETIC:
        altered = synthetic_frames(frames, clean, kind)
        conf, _, _ = run(altered, tracker, estimator)
        print(f"  {kind:<13} occluded frames flagged {np.mean(conf[hit] < low):.3f}, clean frames flagged "
              f"{np.mean(conf[~hit] < low):.3f}, median confidence occluded {np.median(conf[hit]):.3f}")
        sheet.append(cv2.resize(altered[(first + last) // 2], (320, 180)))
    if save:
        cv2.imwrite(str(save), cv2.cvtColor(np.vstack([np.hstack(sheet[:3]), np.hstack(sheet[3:] + [
            np.zeros_like(sheet[0])] * (6 - len(sheet)))]), cv2.COLOR_RGB2BGR))
        print(f"  contact sheet of the occluders: {save}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--videos", action="store_true", help="the two videos only")
    parser.add_argument("--sheet", help="write a PNG of the synthetic occluders here")
    args = parser.parse_args()
    one_thread()
    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar.landmarks.visibility import LOW_VISIBILITY, VisibilityEstimator

    tracker, estimator = FaceTracker(), VisibilityEstimator()
    print(f"LOW_VISIBILITY = {LOW_VISIBILITY} (a frame is flagged when its confidence is below it)")
    videos(tracker, estimator, LOW_VISIBILITY)
    if not args.videos:
        photos(tracker, estimator, LOW_VISIBILITY)
        synthetic(tracker, estimator, LOW_VISIBILITY, args.sheet)


if __name__ == "__main__":
    main()
