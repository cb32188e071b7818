"""Robustness on hard real inputs: no crash, an honest "no face" or a low presence/confidence.

- sad_to_happy: frames with a hand over the face (presence and detections per segment);
- the group photo (small faces, the short-range detector's limit);
- grey photos (muxspace is 350x350 grey);
- tiny faces: the astronaut photo scaled down until the face is lost;
- head roll: the single-face photo rotated in the image plane;
- noise and a blank frame.

Each printed figure is also handed to run_all (``bench/figures.py``); deterministic, so run once.
"""

from __future__ import annotations

import numpy as np

import figures
from common import SHARED, VIDEOS, one_thread, segment_labels


def main():
    one_thread()
    import cv2

    from emotional_avatar.capture import VideoSource
    from emotional_avatar.capture.images import read_rgb
    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar.landmarks import indices as ix

    from emotional_avatar.landmarks.visibility import LOW_VISIBILITY, VisibilityEstimator

    tracker, visibility = FaceTracker(), VisibilityEstimator()
    labels, occluded = segment_labels(VIDEOS[1])
    tracker.reset()
    results, seen = [], []
    for f in VideoSource(SHARED / "video" / VIDEOS[1]):
        results.append(tracker.update(f.rgb))
        seen.append(visibility.update(f.rgb, results[-1].landmarks))
    seen = np.array(seen)
    presence = np.array([r.presence for r in results])
    found = np.array([r.face_found for r in results])
    detections = np.array([r.detected for r in results])
    for name, key, mask in (("hand over the face", "hand", occluded), ("face free", "free", ~occluded)):
        where = f"{VIDEOS[1]}, the {mask.sum()} frames labelled {name} (bench/labels/video_segments.csv), tracked"
        figures.value(f"{key}_face_found", found[mask].mean(), "share", f"{where}: share with a face found")
        figures.value(f"{key}_presence_median", np.median(presence[mask]), "", f"{where}: median FaceMesh presence")
        figures.value(f"{key}_presence_min", presence[mask].min(), "", f"{where}: lowest FaceMesh presence")
        figures.value(f"{key}_redetections", detections[mask].sum(), "frames", f"{where}: frames the detector ran on")
        figures.value(f"{key}_visibility_median", np.median(seen[mask]), "", f"{where}: median face-visibility "
                      "confidence (VisibilityEstimator)")
        figures.value(f"{key}_flagged", np.mean(seen[mask] < LOW_VISIBILITY), "share", f"{where}: share flagged "
                      f"low-confidence (visibility < {LOW_VISIBILITY})")
        print(f"{VIDEOS[1]} {name:<20} frames {mask.sum():4d}  face found {found[mask].mean():.3f}  "
              f"presence median {np.median(presence[mask]):.3f} min {presence[mask].min():.3f}  "
              f"re-detections {detections[mask].sum()}  visibility median {np.median(seen[mask]):.3f}, "
              f"flagged low-confidence {np.mean(seen[mask] < LOW_VISIBILITY):.3f}")

    group = read_rgb(SHARED / "faces" / "unlabelled" / "group_bbt1.jpg")
    r = tracker.process_image(group)
    print(f"group photo {group.shape[1]}x{group.shape[0]}: detections {r.n_faces}, face found {r.face_found}")
    whole = len(tracker.detector.detect(group))
    what = f"group_bbt1.jpg ({group.shape[1]}x{group.shape[0]}, small faces)"
    figures.value("group_faces", r.n_faces, "faces", f"{what}: faces found by FaceTracker.process_image (a still: "
                  "whole image, then a tiled search)")
    figures.value("group_whole_image_faces", whole, "faces", f"{what}: faces the short-range detector finds in one "
                  "whole-image pass")
    print(f"  (the short-range detector is meant for faces within ~2 m: the whole-image pass finds {whole}; "
          "stills fall back to a tiled search)")

    mux = sorted((SHARED / "faces" / "labelled" / "muxspace" / "images").glob("*.jpg"))
    found_grey = [tracker.process_image(read_rgb(p)).face_found for p in mux]
    print(f"grey 350x350 photos: face found in {sum(found_grey)} of {len(mux)}")
    figures.value("grey_faces_found", sum(found_grey), "photos", f"muxspace: grey 350x350 photos with a face found "
                  f"(process_image), of {len(mux)}")
    figures.value("grey_photos", len(mux), "photos", "muxspace photos tried")

    astronaut = read_rgb(SHARED / "faces" / "unlabelled" / "astronaut.png")
    smallest_found, largest_lost = None, None
    for scale in (1.0, 0.5, 0.35, 0.25, 0.15, 0.1):
        small = cv2.resize(astronaut, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        canvas = np.zeros((480, 640, 3), np.uint8)
        h, w = min(small.shape[0], 480), min(small.shape[1], 640)
        canvas[:h, :w] = small[:h, :w]
        r = tracker.process_image(canvas)
        span = (np.linalg.norm(r.landmarks[ix.RIGHT_EYE_OUTER, :2] - r.landmarks[ix.LEFT_EYE_OUTER, :2])
                if r.face_found else float("nan"))
        print(f"astronaut at scale {scale:4.2f} on 640x480 (face ~{int(95 * scale)} px): found {r.face_found}, "
              f"presence {r.presence:.3f}, eye span {span:.1f} px")
        width = int(95 * scale)
        if r.face_found:
            smallest_found = width if smallest_found is None else min(smallest_found, width)
        else:
            largest_lost = width if largest_lost is None else max(largest_lost, width)
    tiny = ("astronaut.png scaled by 1.0-0.1 (INTER_AREA) into the corner of a black 640x480 frame; face width "
            "~95 px x scale")
    if smallest_found is not None:
        figures.value("tiny_smallest_found_px", smallest_found, "px", f"{tiny}: the smallest face width found")
    if largest_lost is not None:
        figures.value("tiny_largest_lost_px", largest_lost, "px", f"{tiny}: the largest face width not found")

    face = read_rgb(SHARED / "faces" / "unlabelled" / "single_face.jpg")
    centre = (face.shape[1] / 2, face.shape[0] / 2)
    angles, rolled = (0, 20, 45, 70, 90, 135, 180), []
    for angle in angles:
        rotated = cv2.warpAffine(face, cv2.getRotationMatrix2D(centre, angle, 1.0), (face.shape[1], face.shape[0]))
        r = tracker.process_image(rotated)
        print(f"single_face rolled {angle:3d} deg: found {r.face_found}, presence {r.presence:.3f}")
        rolled.append(r)
    roll = f"single_face.jpg rolled in the image plane by {', '.join(map(str, angles))} deg"
    figures.value("roll_found", sum(r.face_found for r in rolled), "angles", f"{roll}: angles with a face found, "
                  f"of {len(angles)}")
    figures.value("roll_presence_min", min(r.presence for r in rolled), "", f"{roll}: the lowest presence")

    rng = np.random.default_rng(0)
    for name, text, image in (("noise", "uniform random noise", rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)),
                              ("blank", "black", np.zeros((480, 640, 3), np.uint8))):
        r = tracker.process_image(image)
        print(f"{name}: found {r.face_found}, detections {r.n_faces}")
        figures.value(f"{name}_faces", r.n_faces, "faces", f"a 640x480 {text} frame: faces reported by process_image")


if __name__ == "__main__":
    main()
