"""Person-independent recognition on the labelled photos (../shared/data/faces/labelled).

1. The shipped default: the expression network (face-api.js's FaceExpressionNet, appearance/) on the
   upright face crop, its seven labels pooled into the five classes. Needs no neutral. Its crop size
   (appearance/crop.py: CROP_SCALE) was chosen on the dev half of muxspace (even-indexed subjects); the
   test half is printed separately. The network's training data is not documented by face-api.js; the
   faceapi photos come from the same repository's examples, so they may have been seen in training.
2. The FACS rules (geometry). Each photo is a different person, so no neutral of that person exists: the reference is a *generic*
neutral, the mean (aligned) landmarks of the neutral photos of all *other* people (leave-one-subject-out;
the photo's own subject never contributes). The rules (expression/prototypes.py) then classify the
features. The photos are test data only: nothing here is fitted or shipped.

Also printed, for comparison only (neither is shipped: the photos are test data):
- a leave-one-subject-out SVC trained on the other muxspace photos;
- the same Gaussian-prototype classifier with its means and spreads fitted on half of the muxspace
  subjects (dev) and scored on the other half (test), next to the FACS rules on that same test half.
"""

from __future__ import annotations

import csv

import numpy as np

import figures
from common import SHARED, one_thread, report

MUX_LABELS = {"neutral": "neutral", "happiness": "happy", "surprise": "surprised", "anger": "angry",
              "sadness": "sad"}


def load_photos(tracker, appearance=None):
    """(landmarks (n, 468, 3), labels, subjects, sets, found, network probabilities (n, 7)) of the photos."""
    from emotional_avatar.capture.images import read_rgb
    from emotional_avatar.expression import CLASSES

    items = []
    folder = SHARED / "faces" / "labelled"
    for row in csv.DictReader(open(folder / "muxspace" / "labels.csv")):
        items.append((folder / "muxspace" / "images" / row["image"], MUX_LABELS[row["emotion"]], row["subject"],
                      "muxspace"))
    for set_name in ("faceapi", "pyfeat"):
        for path in sorted((folder / set_name).glob("*.jpg")):
            label = path.stem
            if label in CLASSES:                      # disgusted / fearful are not among the five classes
                items.append((path, label, f"{set_name}:{label}", set_name))
    marks, found, net = [], [], []
    for path, *_ in items:
        rgb = read_rgb(path)
        result = tracker.process_image(rgb)
        found.append(result.face_found)
        marks.append(result.landmarks if result.face_found else np.full((468, 3), np.nan))
        net.append(appearance.read(rgb, result.landmarks).net_probabilities if result.face_found and appearance
                   else np.full(7, np.nan))
    labels = np.array([i[1] for i in items])
    subjects = np.array([i[2] for i in items])
    sets = np.array([i[3] for i in items])
    return np.array(marks), labels, subjects, sets, np.array(found), np.array(net)


def generic_neutral(marks, labels, subjects, found, subject):
    """Mean aligned landmarks of the neutral photos of everyone but ``subject``."""
    from emotional_avatar.expression.features import make_neutral

    pool = np.where(found & (labels == "neutral") & (subjects != subject))[0]
    return make_neutral(marks[pool])


def main():
    one_thread()
    from emotional_avatar.expression import CLASSES
    from emotional_avatar.expression.features import FEATURE_NAMES, features, make_neutral
    from emotional_avatar.expression.prototypes import PrototypeClassifier
    from emotional_avatar.appearance import AppearanceModel, NetworkClassifier
    from emotional_avatar.landmarks import FaceTracker

    marks, labels, subjects, sets, found, net = load_photos(FaceTracker(), AppearanceModel())
    print(f"{len(labels)} photos; face found in {found.sum()} "
          f"(missed: {', '.join(subjects[~found]) or 'none'})")

    # 1. the shipped person-independent default: the expression network
    by_net = np.full(len(labels), "none", dtype=object)
    by_net[found] = np.array(CLASSES)[NetworkClassifier().predict_proba(None, net[found]).argmax(axis=1)]
    for name in ("muxspace", "faceapi", "pyfeat"):
        keep = sets == name
        balanced = report(f"expression network (shipped default): {name}", labels[keep], by_net[keep], list(CLASSES))
        if name == "muxspace":
            figures.value("network_muxspace", balanced, "balanced accuracy", "person-independent expression "
                          f"network (the uncalibrated default), {keep.sum()} muxspace photos of ~190 people; a missed "
                          "face counts as wrong")
    mux_people = sorted(set(subjects[sets == "muxspace"]))
    dev_half = np.isin(subjects, mux_people[0::2]) & (sets == "muxspace")
    test_half = np.isin(subjects, mux_people[1::2]) & (sets == "muxspace")
    for name, keep in (("dev half (crop size chosen here)", dev_half), ("test half", test_half)):
        balanced = report(f"expression network: muxspace {name}", labels[keep], by_net[keep], list(CLASSES))
        figures.value(f"network_muxspace_{name.split()[0]}_half", balanced, "balanced accuracy",
                      f"as network_muxspace, the {name} of the people")

    # 2. the FACS rules on the geometry, from a generic neutral
    rules = PrototypeClassifier()
    X = np.full((len(labels), len(FEATURE_NAMES)), np.nan)
    for i in np.where(found)[0]:
        X[i] = features(marks[i], generic_neutral(marks, labels, subjects, found, subjects[i]))[0]
    predicted = np.where(found, "neutral", "none").astype(object)
    predicted[found] = rules.predict(X[found])
    for name in ("muxspace", "faceapi", "pyfeat"):
        keep = sets == name
        balanced = report(f"rules, generic neutral (leave-subject-out): {name}", labels[keep], predicted[keep],
                          list(CLASSES))
        if name == "muxspace":
            figures.value("rules_muxspace", balanced, "balanced accuracy", "FACS rules on the geometry from a "
                          "generic neutral (the other people's mean), muxspace photos")
    report("rules: all photos (a missed face counts as wrong)", labels, predicted, list(CLASSES))

    # the product's own case: the person's own neutral photo as the reference (muxspace has 5 such people)
    own = []
    for i in np.where(found & (sets == "muxspace") & (labels != "neutral"))[0]:
        ref = np.where(found & (subjects == subjects[i]) & (labels == "neutral"))[0]
        if len(ref):
            value = features(marks[i], make_neutral(marks[ref[0]]))[0]
            own.append((subjects[i], labels[i], rules.predict(value[None])[0]))
    print("\nrules with the person's own neutral photo: " +
          ", ".join(f"{s} {t}->{p}" for s, t, p in own) + f"  ({sum(t == p for _, t, p in own)}/{len(own)})")

    from sklearn.svm import SVC

    mux = np.where((sets == "muxspace") & found)[0]
    loso = np.empty(len(mux), dtype=object)
    for k, i in enumerate(mux):
        train = mux[subjects[mux] != subjects[i]]
        loso[k] = SVC(C=2.0, gamma=1.0).fit(X[train], labels[train]).predict(X[i:i + 1])[0]
    report("reference only (not shippable): SVC trained on the other muxspace people", labels[mux], loso,
           list(CLASSES))

    people = sorted(set(subjects[mux]))
    dev_people = set(people[0::2])
    dev = mux[np.isin(subjects[mux], list(dev_people))]
    test = mux[~np.isin(subjects[mux], list(dev_people))]
    fitted = PrototypeClassifier()
    A = fitted.au(X[dev])                  # the same AU measures, with means and spreads from the dev half
    fitted.means_ = np.array([A[labels[dev] == c].mean(axis=0) for c in CLASSES])
    pooled = np.sqrt(np.mean([A[labels[dev] == c].var(axis=0) for c in CLASSES], axis=0))
    fitted.sigmas_ = np.tile(pooled, (len(CLASSES), 1))
    report(f"FACS rules on the test half of muxspace ({len(test)} photos)", labels[test], rules.predict(X[test]),
           list(CLASSES))
    report(f"reference only (not shippable): prototypes fitted on the dev half ({len(dev)} photos)", labels[test],
           fitted.predict(X[test]), list(CLASSES))


if __name__ == "__main__":
    main()
