"""Per-user calibration on the two shared videos: the calibration's own report against a held-out test (issue 19).

Each video is one person, so per user = calibrated on that person's frames, tested on other frames of the
same person that the calibration never saw (subject-disjoint from everything else by construction: no
other person's frame enters). The product's own code runs: ``validate_landmarks`` is what ``calibrate``
reports (every fold refits the neutral, the pose compensation, C and the SVC on the training takes), and
``UserClassifier`` is what it saves. Splits (labels: bench/labels/video_segments.csv, transitions left out):
- blocks: 12-frame blocks of each class alternate between calibration and test; the calibration's blocks
  are its takes (several short takes per expression, as the wizard records them);
- halves: the first half of each class's frames calibrates (cut into two consecutive takes), the second
  half tests (harder: the crying half ends with a hand over the mouth, the laughing half tilted by ~25 deg);
- small k: a wizard-sized calibration, two takes of 6 frames per class at random places in the first half
  of each class (one in each quarter, so they never overlap) (draw k = 0..24), tested on the second half.
The report should match the held-out figure within 0.05 (issue 19's criterion); both are printed.
Every split is calibrated as the product calibrates by default: the pose-compensated geometry and the
expression network's seven probabilities. The geometry alone (``calibrate --geometry-only``) is run beside it
and summarised over the draws (``VIDEO_geometry_draws_*``): on the crying video its wizard-sized draws missed
laughs stronger than the smiles they recorded.
Also printed: the person-independent network on every labelled frame (nothing fitted: posed footage).
sad_to_happy has no neutral stretch: its calm frames 228-247 are the neutral *reference* (features are
measured against them), not a class. Run from the project root: ``python bench/recognition_videos.py``.
``--stills``: every frame is read as a photo (a fresh detection each, as ``analyze`` and ``calibrate`` read
folders of images): the per-user figures of the photo path, on photos of one person.
Under ``bench/run_all.py`` (benchmarks recognition_videos and recognition_videos_stills) the figures go to
build/bench/results.json: ``VIDEO_network_raw``, ``VIDEO_SPLIT_report`` and ``VIDEO_SPLIT_heldout`` (VIDEO
smile_neutral or sad_to_happy; SPLIT blocks, halves, small_0 ... small_24), and over the draws
``VIDEO_draws_*`` (held-out least and mean, draws below 0.95, reports off by more than 0.05), for the default
and for the geometry alone.
"""

from __future__ import annotations

import argparse

import numpy as np

import figures
from common import VIDEOS, one_thread, report, segment_labels, track_video

BLOCK = 12
#: wizard-sized draws per video (five until 2026-12-21: one in five missed, so five said too little)
DRAWS = 25
#: issue 19's bounds: held-out per user on posed video, and report against held-out
BOUND, MATCH = 0.95, 0.05
#: what each split is, for the figures
SPLITS = {"blocks": "alternate 12-frame blocks of each class, calibration / test (the blocks are the takes)",
          "halves": "the first half of each class calibrates (two consecutive takes), the second half tests",
          **{f"small_{k}": f"a wizard-sized calibration, draw {k}: two takes of 6 frames per class at random "
                           "places in the first half, tested on the second half" for k in range(DRAWS)}}
REFERENCE = {VIDEOS[1]: slice(228, 248)}


def blocks(labels):
    """(calibration rows, their takes, test rows): alternate 12-frame blocks; each block is one take."""
    valid = np.where(labels != "transition")[0]
    block = valid // BLOCK
    train = valid[block % 2 == 0]
    return train, block[block % 2 == 0], valid[block % 2 == 1]


def halves(labels):
    """(calibration rows, their takes, test rows): the first half of each class (two takes), the second half."""
    train, takes, test = [], [], []
    for c in np.unique(labels[labels != "transition"]):
        rows = np.where(labels == c)[0]
        first = rows[: len(rows) // 2]
        train += list(first)
        takes += list(np.arange(len(first)) * 2 // len(first))
        test += list(rows[len(rows) // 2:])
    return np.array(train), np.array(takes), np.array(test)


def small(seed):
    """A split function: two 6-frame takes per class, drawn in the first half of it; the second half tests."""
    def split(labels):
        rng = np.random.default_rng(seed)
        train, takes, test = [], [], []
        for c in np.unique(labels[labels != "transition"]):
            rows = np.where(labels == c)[0]
            first = rows[: len(rows) // 2]
            half = len(first) // 2
            size = min(6, half)                  # the two takes never share a frame
            for take, (low, high) in enumerate(((0, half - size), (half, len(first) - size))):
                start = int(rng.integers(low, high + 1))
                train += list(first[start:start + size])
                takes += [take] * size
            test += list(rows[len(rows) // 2:])
        return np.array(train), np.array(takes), np.array(test)
    return split


def detect_video(video, tracker, appearance):
    """As ``track_video``, but each frame detected afresh (``FaceTracker.process_image``), as photos are."""
    from common import SHARED
    from emotional_avatar.capture import VideoSource

    marks, found, net = [], [], []
    for frame in VideoSource(SHARED / "video" / video):
        result = tracker.process_image(frame.rgb)
        found.append(result.face_found)
        marks.append(result.landmarks if result.face_found else np.full((468, 3), np.nan))
        net.append(appearance.read(frame.rgb, result.landmarks).net_probabilities if result.face_found
                   else np.full(7, np.nan))
    return np.array(marks), np.array(found), np.array(net), None


def fast_labels(video):
    """Raw per-frame labels of ``video`` by the analyzer set for speed: one crop, the network on every other
    frame (``analyze --one-crop --network-every 2``); None where no face."""
    from common import SHARED
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar.landmarks.tracker import ONE_CROP

    analyzer = ExpressionAnalyzer(tracker=FaceTracker(crop_shifts=ONE_CROP), network_every=2)
    return np.array([analyzer.analyze(frame.rgb, index=i).raw_label
                     for i, frame in enumerate(VideoSource(SHARED / "video" / video))], dtype=object)


def calibrated(marks, labels, net, split, reference, classes, title):
    """(report, held-out) balanced accuracies of one split, calibrated as ``calibrate`` does (``net`` None:
    the geometry alone); the report and the held-out confusion are printed under ``title``."""
    from emotional_avatar.expression.calibration import UserClassifier, validate_landmarks
    from emotional_avatar.expression.features import make_neutral, measure_frames

    train, takes, test = split(labels)
    appearance = (None, None) if net is None else (net[train], net[test])
    cal = validate_landmarks(marks[train], labels[train], takes, appearance=appearance[0], reference=reference)
    print(f"\n===== {title}: calibration {len(train)} frames in {len(np.unique(takes))} takes, test "
          f"{len(test)} frames\ncalibration report:\n{cal.text()}")
    neutral = make_neutral(reference if reference is not None else marks[train][labels[train] == "neutral"])
    X, pose = measure_frames(marks, neutral)
    clf = UserClassifier(neutral, X[train], labels[train], head_pose=pose[train], takes=takes,
                         appearance=appearance[0])
    said = np.array(classes)[clf.predict_proba(X[test], appearance=appearance[1], head_pose=pose[test]).argmax(axis=1)]
    held = report(f"held-out test of the saved model (C={clf.C:g}) [{title}]", labels[test], said, classes)
    return cal.balanced_accuracy, held


def summarise(short, kind, pairs, what):
    """Figures over the draws: (n, 2) report / held-out pairs."""
    report_, held = pairs[:, 0], pairs[:, 1]
    gap = np.abs(report_ - held)
    print(f"\n{short} {kind or 'default '}draws: held-out least {held.min():.3f}, mean {held.mean():.3f}, "
          f"{int((held < BOUND).sum())} of {len(held)} below {BOUND}; report off by > {MATCH} in "
          f"{int((gap > MATCH).sum())}, at most {gap.max():.3f}")
    figures.value(f"{short}_{kind}draws_least_heldout", held.min(), "balanced accuracy", f"{what}: the least held-out")
    figures.value(f"{short}_{kind}draws_mean_heldout", held.mean(), "balanced accuracy", f"{what}: the mean held-out")
    figures.value(f"{short}_{kind}draws_below_bound", int((held < BOUND).sum()), "draws",
                  f"{what}: draws whose held-out is below {BOUND}")
    figures.value(f"{short}_{kind}draws_report_off", int((gap > MATCH).sum()), "draws",
                  f"{what}: draws whose report differs from the held-out by more than {MATCH}")
    figures.value(f"{short}_{kind}draws_largest_gap", gap.max(), "balanced accuracy",
                  f"{what}: the largest |report - held-out|")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stills", action="store_true", help="read every frame as a photo")
    args = parser.parse_args()
    one_thread()
    from emotional_avatar.expression import CLASSES
    from emotional_avatar.appearance import AppearanceModel, NetworkClassifier
    from emotional_avatar.landmarks import FaceTracker

    classes = list(CLASSES)
    tracker = FaceTracker()
    rows = []
    for video in VIDEOS:
        labels, _ = segment_labels(video)
        marks, found, net, _ = (detect_video if args.stills else track_video)(video, tracker, AppearanceModel())
        labels = np.where(found, labels, "transition")          # a frame without a face is not scored
        valid = labels != "transition"
        by_net = np.array(classes)[NetworkClassifier().predict_proba(None, net[valid]).argmax(axis=1)]
        pi = report(f"person-independent network, raw per frame [{video}]", labels[valid], by_net, classes)
        short = video.split("_640")[0]
        read = ("every frame read as a photo (a fresh detection each)" if args.stills
                else "tracked frame to frame, as analyze reads a video")
        figures.value(f"{short}_network_raw", pi, "balanced accuracy",
                      f"person-independent network (nothing fitted) on every labelled frame of {video}, raw per "
                      f"frame, {read}; transitions and frames without a face left out")
        rows.append((video, "person-independent network", float("nan"), pi))
        if not args.stills:                   # photos always read the network
            fast = np.array(["none" if label is None else label for label in fast_labels(video)])  # none: no face
            quick = report(f"person-independent, one crop, network every 2nd frame, raw per frame [{video}]",
                           labels[valid], fast[valid], classes)
            figures.value(f"{short}_fast_raw", quick, "balanced accuracy",
                          f"as {short}_network_raw, by the analyzer set for speed: one FaceMesh crop, the network on "
                          "every other frame (analyze --one-crop --network-every 2), its raw labels")
        reference = marks[REFERENCE[video]] if video in REFERENCE else None
        protocol = f"per user on {video} (one person), {read}"
        for network in (True, False):
            kind = "" if network else "geometry_"
            splits = [(f"small {k}", small(k)) for k in range(DRAWS)]
            if network:                        # the geometry alone is only summarised over the draws
                splits = [("blocks", blocks), ("halves", halves), *splits]
            draws = []
            for name, split in splits:
                cal, held = calibrated(marks, labels, net if network else None, split, reference, classes,
                                       f"{video}, split '{name}'{'' if network else ', geometry alone'}")
                if name.startswith("small"):
                    draws.append((cal, held))
                if network:
                    key, what = f"{short}_{name.replace(' ', '_')}", SPLITS[name.replace(" ", "_")]
                    figures.value(f"{key}_report", cal, "balanced accuracy",
                                  f"{protocol}; split: {what}; the calibration's own report (validate_landmarks: "
                                  "folds across its takes, everything refitted per fold)")
                    figures.value(f"{key}_heldout", held, "balanced accuracy",
                                  f"{protocol}; split: {what}; the saved model (UserClassifier) on the test frames "
                                  "it never saw")
                    rows.append((video, name, cal, held))
            summarise(short, kind, np.array(draws),
                      f"{protocol}; {DRAWS} wizard-sized draws (two takes of 6 frames per class in the first half, "
                      f"tested on the second half), calibrated on "
                      f"{'the geometry and the network (the default)' if network else 'the geometry alone'}")
    print(f"\nsummary: balanced accuracy, per user (calibration report vs held-out test)"
          f"{', every frame read as a photo' if args.stills else ''}")
    for video, name, cal, held in rows:
        print(f"{video:<28}{name:<8} report {cal:.3f}   held-out {held:.3f}   difference {cal - held:+.3f}")


if __name__ == "__main__":
    main()
