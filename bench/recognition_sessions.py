"""Cross-session stand-in: calibrated on a video as recorded, used on the same video under another light,
without and with the neutral adaptation (issue 19, part 4).

The light change is made on the real frames (no renders needed): darker (gain 0.55), more contrast in the
shadows (gamma 1.4), a warm cast (RGB x 1.0 / 0.85 / 0.7) and a side light (a left-to-right ramp 1.3 -> 0.5).
Also a camera moved: the frames as a camera turned by 15 deg up or down, or 20 deg to either side, would see
them (the homography K R K^-1 of a rotation about the camera's centre, focal length the frame's width, moved
so that the face stays where it was).
Calibration: as ``calibrate`` makes it by default, the product's ``UserClassifier`` on the pose-compensated
geometry and the expression network's output of the even 12-frame blocks of the original video (the
blocks are its takes). Test: the odd blocks of the relit video, analyzed in sequence by the product's
``ExpressionAnalyzer`` (raw per-frame label), with ``adapt_neutral`` off and on. Also printed: the same
test on the original light (what the calibration gives within its session). sad_to_happy has no neutral
class (its calm frames are only the reference), so the adaptation, which learns from frames called
neutral, cannot act there; it is shown for completeness.
Run from the project root: ``python bench/recognition_sessions.py``. Under ``bench/run_all.py --only
recognition_sessions`` the figures go to build/bench/results.json: ``VIDEO_LIGHT_adapt_off``/``_on`` (balanced
accuracy) and ``VIDEO_LIGHT_adapted_frames`` (VIDEO smile_neutral or sad_to_happy, LIGHT same_light,
another_light, or camera_up, camera_down, camera_left, camera_right).
"""

from __future__ import annotations

import numpy as np

import figures
from common import SHARED, VIDEOS, one_thread, report, segment_labels, track_video
from recognition_videos import REFERENCE, blocks


def relit(rgb: np.ndarray) -> np.ndarray:
    """The frame under another light (see the module docstring)."""
    x = rgb.astype(np.float32) / 255.0
    ramp = np.linspace(1.3, 0.5, x.shape[1], dtype=np.float32)[None, :, None]
    x = (0.55 * x) ** 1.4 * np.array([1.0, 0.85, 0.7], np.float32) * ramp
    return np.clip(x * 255.0 + 0.5, 0, 255).astype(np.uint8)


#: the moved cameras: name -> (axis, degrees); x turns the view up or down, y to a side
CAMERAS = {"camera up": ("x", 15.0), "camera down": ("x", -15.0), "camera left": ("y", 20.0),
           "camera right": ("y", -20.0)}


def moved_camera(axis: str, degrees: float, face_center: np.ndarray):
    """A function of a frame: the frame as a camera turned by ``degrees`` about ``axis`` sees it, the face's
    centre (2,) kept in place."""
    import cv2

    def view(rgb: np.ndarray) -> np.ndarray:
        h, w = rgb.shape[:2]
        K = np.array([[w, 0.0, w / 2], [0.0, w, h / 2], [0.0, 0.0, 1.0]])
        c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
        R = (np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) if axis == "x" else
             np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]))
        H = K @ R @ np.linalg.inv(K)
        moved = H @ np.array([*face_center, 1.0])
        H = np.array([[1, 0, face_center[0] - moved[0] / moved[2]], [0, 1, face_center[1] - moved[1] / moved[2]],
                      [0, 0, 1]]) @ H
        return cv2.warpPerspective(rgb, H, (w, h), borderMode=cv2.BORDER_REPLICATE)
    return view


def labels_of(video, classifier, light, adapt):
    """Raw labels of every frame of ``video`` under ``light`` (a function of the frame) by the product's analyzer."""
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    analyzer = ExpressionAnalyzer(classifier=classifier, visibility=False, adapt_neutral=adapt)
    said = [analyzer.analyze(light(f.rgb), f.time, f.index).raw_label or "none"
            for f in VideoSource(SHARED / "video" / video)]
    adapted = analyzer.adaptation.frames if analyzer.adaptation is not None else 0
    return np.array(said, dtype=object), adapted


def main():
    one_thread()
    from emotional_avatar.appearance import AppearanceModel
    from emotional_avatar.expression import CLASSES
    from emotional_avatar.expression.calibration import UserClassifier
    from emotional_avatar.expression.features import make_neutral, measure_frames

    classes = list(CLASSES)
    rows = []
    for video in VIDEOS:
        labels, _ = segment_labels(video)
        marks, found, net, _ = track_video(video, appearance=AppearanceModel())
        labels = np.where(found, labels, "transition")
        train, takes, test = blocks(labels)
        reference = marks[REFERENCE[video]] if video in REFERENCE else marks[train][labels[train] == "neutral"]
        neutral = make_neutral(reference)
        X, pose = measure_frames(marks, neutral)
        clf = UserClassifier(neutral, X[train], labels[train], head_pose=pose[train], takes=takes,
                             appearance=net[train])
        face = np.nanmean(marks[found][:, :, :2].reshape(-1, 2), axis=0)
        # each view: (the frame as it sees it, how the figures describe it)
        views = {"same light": (lambda rgb: rgb, "as recorded (the same light)"),
                 "another light": (relit, "under another light (relit: darker, more contrast, warm, a side light)"),
                 **{name: (moved_camera(axis, degrees, face), f"as a camera turned {name.split()[1]} sees them "
                           f"({degrees:+g} deg about {axis}, the face kept in place)")
                    for name, (axis, degrees) in CAMERAS.items()}}
        for light_name, (light, seen_as) in views.items():
            for adapt in (False, True):
                said, adapted = labels_of(video, clf, light, adapt)
                name = f"{light_name}, neutral adaptation {'on' if adapt else 'off'}"
                score = report(f"{video}: calibrated as recorded, tested on the odd blocks, {name} "
                               f"({adapted} frames adapted)", labels[test], said[test], classes)
                key = f"{video.split('_640')[0]}_{light_name.replace(' ', '_')}"
                what = (f"per user on {video}: calibrated (UserClassifier) on the even 12-frame blocks as recorded, "
                        f"tested on the odd blocks {seen_as}, the product's ExpressionAnalyzer in sequence, raw "
                        f"per-frame label; neutral adaptation {'on' if adapt else 'off'}")
                figures.value(f"{key}_adapt_{'on' if adapt else 'off'}", score, "balanced accuracy", what)
                if adapt:
                    figures.value(f"{key}_adapted_frames", adapted, "frames",
                                  f"{what}: frames of the whole video that adapted the neutral")
                rows.append((video, name, score))
    print("\nsummary (balanced accuracy, raw per frame, odd blocks)")
    for video, name, score in rows:
        print(f"{video:<28}{name:<45}{score:.3f}")


if __name__ == "__main__":
    main()
