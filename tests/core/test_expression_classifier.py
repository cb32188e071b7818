"""Person-independent rules, per-user SVC calibration, JSON round trip, temporal filter, on real footage."""

from __future__ import annotations

import json

import numpy as np
import pytest

from emotional_avatar.errors import InvalidInputError
from emotional_avatar.expression import CLASSES
from emotional_avatar.expression.calibration import UserClassifier, cross_validate
from emotional_avatar.expression.features import features, make_neutral
from emotional_avatar.expression.persist import from_json, load, save, to_json
from emotional_avatar.expression.prototypes import PrototypeClassifier
from emotional_avatar.expression.temporal import ExpressionFilter
from trackdata import SAD, SMILE, landmarks, segment_labels


def _video_features(video, neutral_frames):
    marks = landmarks(video)
    neutral = make_neutral(marks[neutral_frames])
    return neutral, np.array([features(m, neutral)[0] for m in marks]), segment_labels(video)


def test_rules_from_one_neutral_frame_recognise_the_real_smile():
    _, X, labels = _video_features(SMILE, slice(0, 1))
    predicted = PrototypeClassifier().predict(X)
    assert np.mean(predicted[labels == "happy"] == "happy") > 0.9
    assert np.mean(predicted[1:17] == "neutral") > 0.9
    p = PrototypeClassifier().predict_proba(X)
    assert p.shape == (72, 5) and np.allclose(p.sum(axis=1), 1)


def _calibration_set():
    """Both videos with one shared reference: neutral + happy from the man, sad + happy from the woman
    would mix people, so each person is calibrated on their own frames only (neutral/happy, sad/happy)."""
    neutral, X, labels = _video_features(SMILE, slice(0, 8))
    keep = np.isin(labels, CLASSES)
    return neutral, X[keep], labels[keep].astype(str)


def test_cross_validation_reports_accuracy_confusion_and_warnings():
    _, X, y = _calibration_set()
    report = cross_validate(X, y)
    assert report.classes == ("neutral", "happy")
    assert report.confusion.sum() == len(y) and report.accuracy >= 0.95
    assert "recall" in report.text()
    # a deliberately confused calibration (labels shuffled) must warn
    shuffled = np.random.default_rng(0).permutation(y)
    assert cross_validate(X, shuffled).warnings


def test_user_classifier_on_held_out_segment_of_the_same_person():
    neutral, X, labels = _video_features(SAD, slice(228, 248))
    train = np.r_[0:114, 248:360]       # first half of each segment (the sad half mostly with a hand on the face)
    test = np.r_[114:228, 360:472]      # second half: looking up with a hand over the mouth; laughing, head tilted
    clf = UserClassifier(neutral, X[train], labels[train].astype(str))
    predicted = np.array(CLASSES)[clf.predict_proba(X[test]).argmax(axis=1)]
    recall = [np.mean(predicted[labels[test] == c] == c) for c in ("sad", "happy")]
    assert min(recall) > 0.6 and np.mean(recall) > 0.75


def test_json_round_trip_gives_the_same_probabilities(tmp_path):
    neutral, X, y = _calibration_set()
    clf = UserClassifier(neutral, X, y)
    path = tmp_path / "calibration.json"
    save(clf, path, cross_validate(X, y))
    text = path.read_text()
    assert "pickle" not in text and json.loads(text)["kind"] == "emotional_avatar.calibration"
    again = load(path)
    assert np.allclose(again.predict_proba(X), clf.predict_proba(X), atol=1e-9)
    assert np.allclose(again.neutral.landmarks, neutral.landmarks)


def test_broken_calibration_files_are_clear_errors(tmp_path):
    neutral, X, y = _calibration_set()
    doc = to_json(UserClassifier(neutral, X, y))
    for broken in ({}, {**doc, "schema": 99}, {**doc, "feature_names": ["x"]}, {**doc, "labels": ["happy"]},
                   {**doc, "features": {"shape": [2, 24], "data": [0.0]}}):
        with pytest.raises(InvalidInputError):
            from_json(broken)
    tampered = json.loads(json.dumps(doc))
    tampered["check"]["decision"]["data"][0] += 1.0
    with pytest.raises(InvalidInputError, match="reproduce"):
        from_json(tampered)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InvalidInputError, match="not valid JSON"):
        load(bad)


def test_too_few_frames_or_one_class_is_rejected():
    neutral, X, y = _calibration_set()
    with pytest.raises(InvalidInputError, match="two expressions"):
        UserClassifier(neutral, X[:10], np.array(["neutral"] * 10))
    with pytest.raises(InvalidInputError, match="at least 3"):
        UserClassifier(neutral, X[:12], np.array(["neutral"] * 10 + ["happy"] * 2))


def test_temporal_filter_removes_flicker_but_follows_real_changes():
    _, X, labels = _video_features(SMILE, slice(0, 1))
    p = PrototypeClassifier().predict_proba(X)
    rng = np.random.default_rng(1)
    blips = rng.choice(np.arange(72), 10, replace=False)
    noisy = p.copy()
    noisy[blips] = np.roll(noisy[blips], 2, axis=1)          # single-frame wrong answers
    raw = noisy.argmax(axis=1)
    filt = ExpressionFilter()
    smooth = np.array([filt.update(q)[1] for q in noisy])
    changes = lambda s: int(np.sum(s[1:] != s[:-1]))       # noqa: E731
    # the truth changes twice (neutral -> happy -> neutral); allow one short real excursion on top
    assert changes(smooth) <= 4 and 3 * changes(smooth) < changes(raw)
    truth = np.array([CLASSES.index(v) if v in CLASSES else -1 for v in labels])
    valid = truth >= 0
    assert np.mean(smooth[valid] == truth[valid]) > 0.85     # still follows neutral -> happy -> neutral


def test_analyzer_reports_frames_without_a_face():
    from testdata import shared
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from trackdata import tracker

    t = tracker()
    t.reset()
    analyzer = ExpressionAnalyzer(tracker=t)
    frames = [f for _, f in zip(range(6), VideoSource(shared("video", SMILE)))]
    out = []
    for f in frames:
        out.append(analyzer.analyze(f.rgb, f.time, f.index))
        if f.index == 2:
            out.append(analyzer.analyze(np.zeros_like(f.rgb), f.time + 0.01, 99))
    blank = out[3]
    assert not blank.face_found and blank.label is None and blank.probabilities is None
    assert all(r.face_found and r.label == "neutral" for r in out if r.index != 99)
    assert out[-1].head_euler.shape == (3,) and np.abs(out[-1].head_euler).max() < 10
    t.reset()


def test_c_is_chosen_per_user_and_kept_in_the_calibration():
    from emotional_avatar.expression.calibration import C_CHOICES, select_C
    from emotional_avatar.expression.features import FEATURE_NAMES

    neutral, X, y = _calibration_set()
    clf = UserClassifier(neutral, X, y)
    # the real smile video separates at every C, so the most regularised one is kept
    assert clf.C == C_CHOICES[0] == select_C(X, y)
    # a subtle expression, as brows on the avatar's renders: the man's real neutral frames, every other one
    # with the inner brows lowered by 0.01 eye span. C=2 under-fits it (CV at chance); a larger C is chosen.
    still = X[y == "neutral"].copy()
    brows = [FEATURE_NAMES.index(f) for f in ("inner_brow_raise_r", "inner_brow_raise_l", "brow_gap")]
    still[1::2, brows] -= 0.01
    labels = np.where(np.arange(len(still)) % 2, "angry", "neutral")
    assert cross_validate(still, labels, C=2.0).accuracy < 0.7
    subtle = UserClassifier(neutral, still, labels)
    # held out across consecutive parts with C chosen inside each training part (nested): 0.85 here
    assert subtle.C > C_CHOICES[0] and cross_validate(still, labels).balanced_accuracy > 0.8
    doc = to_json(subtle)
    assert doc["svc"]["C"] == subtle.C
    again = from_json(json.loads(json.dumps(doc)))
    assert again.C == subtle.C and np.allclose(again.predict_proba(still), subtle.predict_proba(still))
    # a file written before C was chosen (C=2) reloads with C=2; a missing C is an error
    old = json.loads(json.dumps(doc))
    old["svc"]["C"] = 2.0
    old.pop("check")
    assert from_json(old).C == 2.0
    old["svc"] = {}
    with pytest.raises(InvalidInputError, match="C"):
        from_json(old)


def test_calibration_with_the_network_round_trips_and_old_files_still_load(tmp_path):
    from trackdata import network_outputs

    neutral, X, labels = _video_features(SMILE, slice(0, 8))
    keep = np.isin(labels, CLASSES)
    A = network_outputs(SMILE)[keep]
    clf = UserClassifier(neutral, X[keep], labels[keep].astype(str), appearance=A)
    assert clf.uses_appearance
    with pytest.raises(InvalidInputError, match="expression network"):
        clf.predict_proba(X[keep])
    path = tmp_path / "with_network.json"
    save(clf, path)
    doc = json.loads(path.read_text())
    assert doc["schema"] == 5 and doc["appearance"]["shape"] == [int(keep.sum()), 7]
    again = load(path)
    assert np.allclose(again.predict_proba(X[keep], A), clf.predict_proba(X[keep], A), atol=1e-9)
    tampered = json.loads(json.dumps(doc))
    tampered["appearance"]["data"][0] += 0.5
    with pytest.raises(InvalidInputError, match="reproduce"):
        from_json(tampered)
    # a schema-1 file (before the network) is a geometry-only model and keeps working
    old = to_json(UserClassifier(neutral, X[keep], labels[keep].astype(str), balanced=False))   # as made then
    old["schema"] = 1
    legacy = from_json(old)
    assert not legacy.uses_appearance and legacy.predict_proba(X[keep]).shape == (int(keep.sum()), 5)


def test_the_network_lifts_the_held_out_half_of_the_crying_video():
    """Calibrated on the first half of each segment, tested on the second (bench/videos.py 'halves')."""
    from trackdata import network_outputs

    neutral, X, labels = _video_features(SAD, slice(228, 248))
    A = network_outputs(SAD)
    train, test = np.r_[0:114, 248:360], np.r_[114:228, 360:472]
    y = labels.astype(str)
    with_net = UserClassifier(neutral, X[train], y[train], appearance=A[train])
    predicted = np.array(CLASSES)[with_net.predict_proba(X[test], A[test]).argmax(axis=1)]
    recall = [np.mean(predicted[y[test] == c] == c) for c in ("sad", "happy")]
    assert np.mean(recall) >= 0.92, recall           # measured 0.943; geometry alone 0.886


def test_analyzer_flags_the_hand_and_holds_the_label_through_it():
    """Person-independent, end to end on the crying/laughing video: the hand frames (64-227) are flagged
    low-confidence and the filtered label stays right through them."""
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from testdata import shared
    from trackdata import tracker

    analyzer = ExpressionAnalyzer(tracker=tracker())
    tracker().reset()
    out = [analyzer.analyze(f.rgb, f.time, f.index) for f in VideoSource(shared("video", SAD))]
    tracker().reset()
    labels = segment_labels(SAD)
    low = np.array([r.low_confidence for r in out])
    hand = np.zeros(len(out), bool)
    hand[64:228] = True
    clear = (labels != "transition") & ~hand
    assert low[hand].mean() >= 0.8 and low[clear].mean() <= 0.05
    filtered = np.array([r.label for r in out])
    keep = labels != "transition"
    assert np.mean(filtered[keep] == labels[keep]) >= 0.95
    assert all(r.appearance is not None and r.appearance.shape == (7,) for r in out)


def test_an_unseen_frame_holds_the_belief_and_a_missing_face_lets_it_drift():
    f = ExpressionFilter()
    happy = np.array([0.02, 0.9, 0.04, 0.02, 0.02])
    for _ in range(10):
        belief, label = f.update(happy)
    for _ in range(50):                                    # a hand over the face: visibility ~0
        held, held_label = f.update(np.array([0.1, 0.1, 0.6, 0.1, 0.1]), weight=0.0)
    assert np.allclose(held, belief) and held_label == label == CLASSES.index("happy")
    half, _ = f.update(np.array([0.1, 0.1, 0.6, 0.1, 0.1]), weight=0.5)
    assert half[CLASSES.index("angry")] > held[CLASSES.index("angry")]
    for _ in range(50):                                    # no face at all: drifts towards uniform
        drifted, _ = f.update(None)
    assert drifted.max() - drifted.min() < 0.05


def test_a_calibration_keeps_how_its_frames_were_tracked():
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer
    from emotional_avatar.landmarks.tracker import CROP_SHIFTS

    neutral, X, y = _calibration_set()
    doc = to_json(UserClassifier(neutral, X, y))
    assert doc["crop_shifts"] == list(CROP_SHIFTS) and from_json(doc).crop_shifts == CROP_SHIFTS
    one = from_json({**doc, "crop_shifts": [0.0]})
    assert ExpressionAnalyzer(classifier=one, visibility=False).tracker.crop_shifts == (0.0,)
    # files from before schema 3 were tracked with one crop, and live mode tracks them that way
    older = {k: v for k, v in to_json(UserClassifier(neutral, X, y, balanced=False)).items() if k != "crop_shifts"}
    assert from_json({**older, "schema": 2}).crop_shifts == (0.0,)
    for bad in ([], [0.5], ["up"], [True], None):
        with pytest.raises(InvalidInputError, match="crop_shifts"):
            from_json({**doc, "crop_shifts": bad})


def _svc_fits():
    """Real calibration sets: neutral/happy (the man, with the network), sad/happy (the woman), and the
    three classes of both together, each at the smallest and the largest C (many and few support vectors)."""
    from emotional_avatar.expression.calibration import C_CHOICES, build_svc, design
    from trackdata import network_outputs

    neutral_x, X1, y1 = _video_features(SMILE, slice(0, 8))
    _, X2, y2 = _video_features(SAD, slice(228, 248))
    k1, k2 = np.isin(y1, CLASSES), np.isin(y2, CLASSES)
    sets = {"neutral/happy": (design(X1[k1], network_outputs(SMILE)[k1]), y1[k1]),
            "sad/happy": (design(X2[k2]), y2[k2]),
            "neutral/happy/sad": (design(np.vstack([X1[k1], X2[k2]])), np.concatenate([y1[k1], y2[k2]]))}
    for name, (Z, y) in sets.items():
        for C in (C_CHOICES[0], C_CHOICES[-1]):
            yield name, C, Z, build_svc(C, balanced=False).fit(Z, y.astype(str))   # libsvm as it is


def test_numpy_probabilities_are_libsvms():
    """ExpressionSVC's probabilities (numpy, libsvm_proba) are libsvm's own, row by row and in a batch."""
    seen = set()
    for name, C, Z, svc in _svc_fits():
        libsvm = svc.svm_.predict_proba(Z)
        assert np.abs(svc.predict_proba(Z) - libsvm).max() < 1e-9, (name, C)
        rows = np.array([svc.proba_(z[None])[0] for z in Z[::7]])
        assert np.abs(rows - libsvm[::7]).max() < 1e-9, (name, C)
        seen.add(len(svc.classes_))
        # the tolerance is tight enough to tell: the exact solution of the coupling is further from libsvm's
        assert np.abs(_exact_coupling(svc, Z) - libsvm).max() > 1e-6, (name, C)
    assert seen == {2, 3}


def _exact_coupling(svc, Z):
    """Wu-Lin-Weng method 2 solved exactly (min p'Qp with sum(p) = 1), not iterated to libsvm's tolerance."""
    k = len(svc.classes_)
    out = []
    for z in Z:
        r = np.zeros((k, k))
        r[np.triu_indices(k, 1)] = svc.proba_.pairwise(z)
        r = r + np.tril(1 - r.T, -1)
        Q = -r.T * r
        np.fill_diagonal(Q, [sum(r[j, t] ** 2 for j in range(k) if j != t) for t in range(k)])
        system = np.block([[Q, np.ones((k, 1))], [np.ones((1, k)), np.zeros((1, 1))]])
        out.append(np.linalg.solve(system, np.r_[np.zeros(k), 1.0])[:k])
    return np.array(out)


def test_numpy_probabilities_reject_what_libsvm_would_not_take():
    _, _, Z, svc = next(_svc_fits())
    with pytest.raises(ValueError):
        svc.proba_(Z[:1, :-1])
    bad = Z[:2].copy()
    bad[1, 0] = np.nan
    with pytest.raises(ValueError):
        svc.proba_(bad)
