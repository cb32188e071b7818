"""Person-independent recognition on the labelled photos, leave-subjects-out (issue 19).

Every photo of ../shared/data/faces/labelled is analyzed as ``analyze`` reads photos (stills: a fresh
detection each, no tracking, no filter). Protocol:
- Options for the network's input (test-time augmentation: mirror, crop scales; crop alignment) were
  chosen on the *dev* half of the muxspace subjects (even-indexed in name order) only. The *test*
  half (odd-indexed subjects, never looked at for any choice), the posed photos (faceapi, pyfeat; 11
  people) and every photo are reported per option, so a choice that only fits dev shows.
- A combination of the network with the geometry (logistic regression on the network's probabilities
  and AU measures from a generic neutral) is trained with subject-disjoint folds: 5 folds over the
  muxspace subjects (GroupKFold), each subject's photos predicted by a model that never saw that person
  (nor, for the geometry's generic neutral, their photos). It is a reference: the photos are test data
  and nothing fitted on them ships.
Per class recall and the confusion matrix are printed for each row that counts.

Run from the project root: ``python bench/recognition_photos.py`` (landmarks cached in
build/recognition_photos.npz; ``--fresh`` re-detects). Under ``bench/run_all.py --only recognition_photos``
the figures go to build/bench/results.json (keys below, ``bench/figures.py``) and docs/recognition.md's table.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import figures
from common import ROOT, one_thread, report
from photos import load_photos

CACHE = ROOT / "build" / "recognition_photos.npz"
#: the photo subsets every option is scored on: (key, what it includes)
SUBSETS = (("dev", "the dev half of the muxspace people (even-indexed in name order; options were chosen here)"),
           ("test", "the test half of the muxspace people (odd-indexed; never used for a choice)"),
           ("muxspace", "all 197 muxspace in-the-wild photos of ~190 people"),
           ("posed", "the posed photos (faceapi, pyfeat)"),
           ("all", "every labelled photo (muxspace and posed)"))
#: stable figure keys of the test-time options
KEYS = {"one crop": "one_crop", "mirror": "mirror", "scales 1.0/1.1/1.2": "scales_3",
        "mirror + scales 1.0/1.1/1.2": "mirror_scales_3", "mirror + scales 1.0/1.2": "mirror_scales_2",
        "eye-aligned, side 2.0, centre 0.4 down": "eye_side_20", "eye-aligned, side 2.4, centre 0.5 down":
        "eye_side_24", "eye-aligned, side 2.8, centre 0.6 down": "eye_side_28"}
#: what every balanced accuracy here is: common.report's mean of per-class recalls, where a photo without a
#: face found counts as wrong (no label is no right label)
MISSED = "a photo where no face was found counts as wrong"
PROTOCOL = ("person-independent, the shipped network on the photos in stills mode (a fresh detection each); "
            f"nothing fitted on them; {MISSED}")


def recall(truth, predicted, c, classes) -> float:
    """Share of the photos of class ``c`` predicted as ``c`` (a photo with no face found counts as wrong, as in
    common.report, so the recalls average to its balanced accuracy)."""
    truth, predicted = np.asarray(truth), np.asarray(predicted)
    return float(np.mean(predicted[truth == c] == c))


def cached_photos(fresh: bool):
    """(landmarks, labels, subjects, sets, found, rgb list) of every labelled photo, stills mode."""
    from emotional_avatar.capture.images import read_rgb
    from emotional_avatar.landmarks import FaceTracker

    marks, labels, subjects, sets, found, _ = (None,) * 6
    if CACHE.is_file() and not fresh:
        with np.load(CACHE, allow_pickle=False) as z:
            marks, labels, subjects, sets, found = (z[k] for k in ("marks", "labels", "subjects", "sets", "found"))
            paths = list(z["paths"])
    else:
        marks, labels, subjects, sets, found, _ = load_photos(FaceTracker())
        paths = [str(p) for p in photo_paths()]
        CACHE.parent.mkdir(exist_ok=True)
        np.savez(CACHE, marks=marks, labels=labels, subjects=subjects, sets=sets, found=found, paths=np.array(paths))
    return marks, labels, subjects, sets, found, [read_rgb(p) for p in paths]


def photo_paths():
    """The photos in load_photos' order."""
    import csv

    from common import SHARED
    from emotional_avatar.expression import CLASSES

    folder = SHARED / "faces" / "labelled"
    paths = [folder / "muxspace" / "images" / row["image"]
             for row in csv.DictReader(open(folder / "muxspace" / "labels.csv"))]
    for set_name in ("faceapi", "pyfeat"):
        paths += [p for p in sorted((folder / set_name).glob("*.jpg")) if p.stem in CLASSES]
    return paths


def network_probabilities(net, rgbs, marks, found, option):
    """(n, 7) network probabilities under one test-time option (NaN where no face)."""
    from emotional_avatar.appearance.crop import face_crop

    out = np.full((len(rgbs), 7), np.nan)
    for i in np.where(found)[0]:
        if option == "one crop":
            crops = [face_crop(rgbs[i], marks[i])]
        elif option.startswith("eye-aligned"):
            crops = [eye_crop(rgbs[i], marks[i], **OPTIONS[option])]
        else:
            crops = tta_crops(rgbs[i], marks[i], **OPTIONS[option])
        out[i] = np.mean([net(c) for c in crops], axis=0)
    return out


def tta_crops(rgb: np.ndarray, landmarks: np.ndarray, mirror: bool = True,
              scales: tuple[float, ...] = (1.1,), size: int = 112) -> list[np.ndarray]:
    """Test-time augmentation: the face crop at each of ``scales``, and (``mirror``) each mirrored.

    Averaging the network over mirrored crops cancels the left/right biases of one view (a face turned
    to one side, light from one side); several scales make it less sensitive to how tightly the
    landmarks frame the face. Each crop is one more forward pass (~2.5 ms).
    """
    from emotional_avatar.appearance.crop import face_crop

    crops = [face_crop(rgb, landmarks, scale, size) for scale in scales]
    if mirror:
        crops += [np.ascontiguousarray(c[:, ::-1]) for c in crops]
    return crops


def eye_crop(rgb: np.ndarray, landmarks: np.ndarray, side: float, down: float, size: int = 112) -> np.ndarray:
    """Alignment by the eyes, as face alignment usually is: the eye line horizontal, the square's side
    ``side`` eye spans (outer corners), its centre ``down`` eye spans below the eyes' midpoint."""
    import cv2

    from emotional_avatar.landmarks import indices as ix

    right, left = landmarks[ix.RIGHT_EYE_OUTER, :2], landmarks[ix.LEFT_EYE_OUTER, :2]
    span = float(np.linalg.norm(left - right))
    angle = float(np.degrees(np.arctan2(*(left - right)[::-1])))
    normal = np.array([-(left - right)[1], (left - right)[0]]) / max(span, 1e-9)   # image "down" in the face
    centre = (left + right) / 2 + down * span * normal
    warp = cv2.getRotationMatrix2D((float(centre[0]), float(centre[1])), angle, size / (side * span))
    warp[:, 2] += size / 2 - centre
    return cv2.warpAffine(rgb, warp, (size, size), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)


#: test-time options (tta_crops); chosen on the dev half only
OPTIONS = {
    "mirror": {"mirror": True, "scales": (1.1,)},
    "scales 1.0/1.1/1.2": {"mirror": False, "scales": (1.0, 1.1, 1.2)},
    "mirror + scales 1.0/1.1/1.2": {"mirror": True, "scales": (1.0, 1.1, 1.2)},
    "mirror + scales 1.0/1.2": {"mirror": True, "scales": (1.0, 1.2)},
    "eye-aligned, side 2.0, centre 0.4 down": {"side": 2.0, "down": 0.4},
    "eye-aligned, side 2.4, centre 0.5 down": {"side": 2.4, "down": 0.5},
    "eye-aligned, side 2.8, centre 0.6 down": {"side": 2.8, "down": 0.6},
}


def generic_features(marks, labels, subjects, found, train):
    """AU measures of every photo from a generic neutral: the mean neutral photo of the ``train`` subjects."""
    from emotional_avatar.expression.features import features, make_neutral
    from emotional_avatar.expression.units import to_au

    pool = np.where(found & (labels == "neutral") & train)[0]
    neutral = make_neutral(marks[pool])
    X = np.zeros((len(marks), 15))
    for i in np.where(found)[0]:
        X[i] = to_au(features(marks[i], neutral)[0][None])[0]
    return X


def stacked(net, marks, labels, subjects, sets, found, folds=5):
    """Subject-disjoint predictions of a logistic regression on [log network probabilities, AU measures]."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GroupKFold
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    predicted = np.full(len(labels), "none", dtype=object)
    rows = np.where(found)[0]
    for train_i, test_i in GroupKFold(n_splits=folds).split(rows, groups=subjects[rows]):
        train, test = rows[train_i], rows[test_i]
        in_train = np.isin(subjects, subjects[train])
        X = generic_features(marks, labels, subjects, found, in_train)
        Z = np.hstack([np.log(np.clip(net, 1e-4, 1)), X])
        model = make_pipeline(StandardScaler(), LogisticRegression(C=0.3, class_weight="balanced", max_iter=2000))
        predicted[test] = model.fit(Z[train], labels[train]).predict(Z[test])
    return predicted


def modes(rgbs, labels, found, seed=0):
    """The product's ExpressionAnalyzer over the photos in a random order: as stills, and as one sequence
    (tracked from photo to photo and temporally filtered: how a folder was read before issue 19)."""
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    order = np.random.default_rng(seed).permutation(len(rgbs))
    out = {}
    for name, stills in (("stills (now)", True), ("one sequence, filtered label (before)", False)):
        analyzer = ExpressionAnalyzer(stills=stills)
        said = np.full(len(rgbs), "none", dtype=object)
        raw = np.full(len(rgbs), "none", dtype=object)
        for i in order:
            result = analyzer.analyze(rgbs[i])
            said[i], raw[i] = result.label or "none", result.raw_label or "none"
        out[name] = (said, raw)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fresh", action="store_true")
    args = parser.parse_args()
    one_thread()
    from emotional_avatar.appearance import load_expression_net, pool_probabilities
    from emotional_avatar.expression import CLASSES

    classes = list(CLASSES)
    marks, labels, subjects, sets, found, rgbs = cached_photos(args.fresh)
    print(f"{len(labels)} photos, face found in {found.sum()}; stills mode (a fresh detection per photo)")
    mux = sets == "muxspace"
    people = sorted(set(subjects[mux]))
    dev = mux & np.isin(subjects, people[0::2])
    test = mux & np.isin(subjects, people[1::2])
    posed = ~mux
    net = load_expression_net()
    by_option, summary = {}, []
    for option in ("one crop", *OPTIONS):
        t0 = time.perf_counter()
        p = network_probabilities(net, rgbs, marks, found, option)
        ms = 1000 * (time.perf_counter() - t0) / found.sum()
        by_option[option] = p
        predicted = np.full(len(labels), "none", dtype=object)
        predicted[found] = np.array(classes)[pool_probabilities(p[found]).argmax(axis=1)]
        scores = {}
        subsets = {"dev": dev, "test": test, "muxspace": mux, "posed": posed, "all": np.ones(len(labels), bool)}
        for name, what in SUBSETS:
            keep = subsets[name]
            scores[name] = report(f"network, {option} [{name}]", labels[keep], predicted[keep], classes)
            figures.value(f"network_{KEYS[option]}_{name}", scores[name], "balanced accuracy",
                          f"{PROTOCOL}; input: {option}; photos: {what}")
        if option == "one crop":
            for c in classes:
                figures.value(f"network_one_crop_muxspace_recall_{c}", recall(labels[mux], predicted[mux], c, classes),
                              "recall", f"{PROTOCOL}; input: one crop; photos: {SUBSETS[2][1]}; the {c} photos "
                              "recognised as such")
        # ms is printed only: unpinned on a shared machine it moves by several times from run to run (the
        # per-pass cost of record is bench/speed.py's network_ms, pinned to one core)
        summary.append((option, scores, ms))
    print(f"\nsummary (balanced accuracy; {MISSED})")
    names = [name for name, _ in SUBSETS]
    print(f"{'option':<30}" + "".join(f"{k:>9}" for k in names) + "   ms/face (network only)")
    for option, scores, ms in summary:
        print(f"{option:<30}" + "".join(f"{scores[k]:>9.3f}" for k in names) + f"   {ms:.1f}")
    best = max(summary, key=lambda row: row[1]["dev"])[0]
    print(f"chosen on dev: {best}")

    order = ("the product's ExpressionAnalyzer (analyze) on the 197 muxspace photos in a random order "
             f"(seed 0); {MISSED}")
    for name, (said, raw) in modes(rgbs, labels, found).items():
        keep = sets == "muxspace"
        score = report(f"analyze on the muxspace photos in a random order, {name}: label", labels[keep], said[keep],
                       classes)
        if "before" in name:
            figures.value("analyze_sequence_label", score, "balanced accuracy",
                          f"{order}, read as one sequence (tracked from photo to photo, temporally filtered: how a "
                          "folder was read before issue 19): the filtered label")
            score = report(f"... the same run's raw_label", labels[keep], raw[keep], classes)
            figures.value("analyze_sequence_raw_label", score, "balanced accuracy",
                          f"{order}, read as one sequence (tracked, no filter on raw_label): raw_label")
        else:
            figures.value("analyze_stills_label", score, "balanced accuracy",
                          f"{order}, stills mode (each photo on its own, as analyze reads photos now): label")

    for option in ("one crop", best):
        predicted = stacked(by_option[option], marks, labels, subjects, sets, found)
        for name, keep, key in (("muxspace, 5 subject-disjoint folds", mux, "muxspace"), ("test half", test, "test")):
            score = report(f"reference only (fitted on the photos): network ({option}) + geometry, logistic "
                           f"regression, {name}", labels[keep], predicted[keep], classes)
            figures.value(f"stacked_{KEYS[option]}_{key}", score, "balanced accuracy",
                          f"reference, not shipped: logistic regression on the network's log-probabilities (input "
                          f"{option}) and AU measures from a generic neutral, 5 subject-disjoint folds over the "
                          f"muxspace people (each predicted by a model that never saw them); photos: "
                          f"{dict(SUBSETS)[key]}")


if __name__ == "__main__":
    main()
