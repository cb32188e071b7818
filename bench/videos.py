"""Recognition on the two shared videos, frame by frame, against bench/labels/video_segments.csv.

1. Person-independent: the expression network (the shipped default; no neutral needed), and the FACS
   rules with neutral = the first frames with a face (smile_neutral: frame 0, as a user would start;
   sad_to_happy has no neutral, so its calm transition frames 228-247 stand in).
2. Per-user SVC calibrated on *other* frames of the same person, the head pose compensated (geometry only,
   the default, and geometry + network, as ``calibrate --with-network``), two splits:
   - blocks: alternate 12-frame blocks (train on even blocks, test on odd ones);
   - halves: first half of each labelled segment for training, second half for testing (harder: the
     second half of the sad part has her looking up with a hand over the mouth; the happy part ends
     laughing with the head tilted by ~25 degrees).
3. Label flicker (number of label changes) raw vs after the temporal filter, and the filtered label
   as the analyzer gives it: the evidence of each frame tempered by its visibility
   (landmarks/visibility.py), so the label holds through a hand over the face.
Transition frames are left out of every rate.
"""

from __future__ import annotations

import numpy as np

import figures
from common import VIDEOS, one_thread, report, segment_labels, track_video

NEUTRAL_FRAMES = {VIDEOS[0]: slice(0, 1), VIDEOS[1]: slice(228, 248)}


def splits(labels):
    valid = np.where(labels != "transition")[0]
    block = (np.arange(len(labels)) // 12) % 2
    yield "blocks", valid[block[valid] == 0], valid[block[valid] == 1]
    train, test = [], []
    for c in np.unique(labels[valid]):
        idx = valid[labels[valid] == c]
        train += list(idx[: len(idx) // 2])
        test += list(idx[len(idx) // 2:])
    yield "halves", np.array(train), np.array(test)


def changes(sequence) -> int:
    s = np.asarray(sequence)
    return int(np.sum(s[1:] != s[:-1]))


def main():
    one_thread()
    from emotional_avatar.expression import CLASSES
    from emotional_avatar.expression.calibration import UserClassifier, cross_validate
    from emotional_avatar.expression.features import FEATURE_NAMES, make_neutral, measure_frames
    from emotional_avatar.expression.prototypes import PrototypeClassifier
    from emotional_avatar.expression.temporal import ExpressionFilter
    from emotional_avatar.appearance import AppearanceModel, NetworkClassifier
    from emotional_avatar.landmarks import FaceTracker

    from emotional_avatar.landmarks.visibility import VisibilityEstimator

    tracker, appearance = FaceTracker(), AppearanceModel()

    def filtered_labels(probabilities, seen):
        f = ExpressionFilter()
        return np.array([classes[f.update(p, v)[1]] for p, v in zip(probabilities, seen)])
    classes = list(CLASSES)
    for video in VIDEOS:
        labels, occluded = segment_labels(video)
        marks, found, net, seen = track_video(video, tracker, appearance, VisibilityEstimator())
        print(f"\n===== {video}: {len(labels)} frames, face found in {found.sum()}, "
              f"{occluded.sum()} frames with a hand over the face")
        neutral = make_neutral(marks[NEUTRAL_FRAMES[video]])
        X, head = np.full((len(marks), len(FEATURE_NAMES)), np.nan), np.full((len(marks), 3), np.nan)
        X[found], head[found] = measure_frames(marks[found], neutral)
        valid = labels != "transition"
        by_net = np.array(classes)[NetworkClassifier().predict_proba(None, net).argmax(axis=1)]
        report(f"person-independent expression network, raw per frame [{video}]", labels[valid], by_net[valid],
               classes)
        if occluded.any():
            print(f"  occluded frames: accuracy {np.mean(by_net[occluded] == labels[occluded]):.3f}; unoccluded "
                  f"{np.mean(by_net[valid & ~occluded] == labels[valid & ~occluded]):.3f}")
        net_filtered = filtered_labels(NetworkClassifier().predict_proba(None, net), seen)
        report(f"person-independent expression network, filtered with visibility (the analyzer's label) [{video}]",
               labels[valid], net_filtered[valid], classes)
        p = PrototypeClassifier().predict_proba(X)
        raw = np.array(classes)[p.argmax(axis=1)]
        filt = ExpressionFilter()
        filtered = np.array([classes[filt.update(q)[1]] for q in p])
        report(f"person-independent rules, raw per frame [{video}]", labels[valid], raw[valid], classes)
        report(f"person-independent rules, temporally filtered [{video}]", labels[valid], filtered[valid], classes)
        print(f"label changes: raw {changes(raw)}, filtered {changes(filtered)}, "
              f"truth {changes(labels[valid])} (over the labelled frames)")
        for name, train, test in splits(labels):
            for kind, A in (("geometry + network", net), ("geometry only", None)):
                clf = UserClassifier(neutral, X[train], labels[train], appearance=None if A is None else A[train],
                                     head_pose=head[train])
                predicted = np.array(classes)[clf.predict_proba(X[test], None if A is None else A[test], head[test])
                                              .argmax(axis=1)]
                balanced = report(f"per-user SVC ({kind}, C={clf.C:g}), split '{name}': train {len(train)} / test "
                                  f"{len(test)} [{video}]", labels[test], predicted, classes)
                figures.value(f"{video.split('_640')[0]}_{name}_{'geometry' if A is None else 'with_network'}", balanced,
                              "balanced accuracy", f"per-user SVC ({kind}) calibrated on this person's own frames, "
                              f"split '{name}' of {video}, raw per frame")
                every = np.arange(len(labels))     # the filter runs over the whole clip, scored on the test frames
                smoothed = filtered_labels(clf.predict_proba(X[every], None if A is None else A[every], head[every]),
                                           seen)
                print(f"  filtered with visibility (the analyzer's label): balanced "
                      f"{np.mean([np.mean(smoothed[test][labels[test] == c] == c) for c in set(labels[test])]):.3f}")
                occ = occluded[test]
                if occ.any():
                    print(f"  occluded test frames: accuracy {np.mean(predicted[occ] == labels[test][occ]):.3f} "
                          f"(n={occ.sum()}); unoccluded {np.mean(predicted[~occ] == labels[test][~occ]):.3f}")
        cv = cross_validate(X[valid], labels[valid], appearance=net[valid])
        print(f"\ncalibration report on all labelled frames [{video}]\n{cv.text()}")


if __name__ == "__main__":
    main()
