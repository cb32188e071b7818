"""Per-user expression classifier: an SVC (libsvm, as the paper) trained on the user's own frames.

The report is a held-out test across takes (issue 19): folds never split one take, and the neutral
reference, the pose compensation, C and the SVC are all rebuilt inside each training fold (nested), so
the figure is what a new take of the same person gets. Nonsense labels score near chance and are refused.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError
from ..landmarks.tracker import CROP_SHIFTS
from . import CLASSES
from .features import FEATURE_NAMES, Neutral, make_neutral, measure_frames
from .libsvm_proba import LibsvmProbabilities
from .pose_compensation import PoseCompensation, check_head_pose, fit_pose_compensation
from .units import to_au

log = logging.getLogger(__name__)

#: below this recall across takes a class is reported as unreliable (the panel shows it in red)
WARN_RECALL = 0.60
#: two classes whose held-out frames go to each other at least this often (summed both ways) look alike:
#: the same recording given twice, or two expressions the user makes the same way
ALIKE_CONFUSION = 0.5
#: a calibration whose balanced accuracy across takes is not above chance by at least this share of the way
#: to 1 is refused: it has learnt nothing that holds from one take to the next (nonsense labels: issue 19)
REFUSE_MARGIN = 0.25
#: a class recorded in one take only is cut into this many consecutive parts to validate across
PARTS_OF_ONE_TAKE = 3
# C=2 as OpenSeeFace's expression SVM. No StandardScaler and a fixed gamma: every feature is already in one
# physical unit (a fraction of the neutral's eye span), and per-feature scaling blew up features that only
# carry noise for a given person (on the sad/happy video, held-out balanced accuracy 0.53 with scaling vs 0.86).
# The SVC sees the AU measures (left/right pooled, units.py): 0.89 instead of 0.86 on that split, same elsewhere.
SVC_PARAMS = {"C": 2.0, "kernel": "rbf", "gamma": 1.0}
# C is chosen per user among these: the smallest whose balanced accuracy on held-out takes of the calibration
# (inside each training fold when the report is made: nested) is within C_TOLERANCE of the best. C=2 (strong
# regularisation) is what extrapolates best on the real videos, and their CV is 1.0 at every C, so they keep
# it; subtle expressions (the avatar's renders: brows move ~0.01 eye span) need a larger C, and with C=2 their
# Platt probabilities even invert (30 calibration renders: 0.8 held-out accuracy at C=2000 against 0.01 at C=2;
# bench/NOTES.md).
C_CHOICES = (2.0, 20.0, 200.0, 2000.0)
C_TOLERANCE = 0.01
#: the expression network's seven probabilities join the AU measures scaled by this (they span 0-1, the AU
#: measures ~0.01-0.1 eye spans; with gamma 1 a larger weight lets the network outvote the user's own
#: geometry, a smaller one leaves it unheard; bench/NOTES.md has the sweep on the videos and the renders)
APPEARANCE_WEIGHT = 0.1
N_APPEARANCE = 7


@dataclass
class CalibrationReport:
    """Validated across takes: balanced accuracy, per-class recall, confusion (rows true, columns predicted).

    ``folds``: how many held-out takes; ``across``: "takes" (every class recorded in two or more takes) or
    "parts" (some class in one take only, cut into consecutive parts: closer in time, so optimistic);
    ``weak``: classes below ``WARN_RECALL``; ``alike``: pairs of classes mistaken for each other.
    """

    classes: tuple[str, ...]
    accuracy: float
    recall: dict[str, float]
    confusion: np.ndarray
    folds: int
    warnings: list[str] = field(default_factory=list)
    balanced_accuracy: float = float("nan")
    across: str = "takes"
    weak: list[str] = field(default_factory=list)
    alike: list[tuple[str, str]] = field(default_factory=list)

    @property
    def chance(self) -> float:
        """The balanced accuracy of guessing."""
        return 1.0 / len(self.classes)

    @property
    def near_chance(self) -> bool:
        """True when the balanced accuracy is within ``REFUSE_MARGIN`` of chance (nothing learnt)."""
        return self.balanced_accuracy < self.chance + REFUSE_MARGIN * (1.0 - self.chance)

    def text(self) -> str:
        """Human-readable summary with the confusion matrix."""
        width = max(len(c) for c in self.classes) + 2
        lines = [f"balanced accuracy {self.balanced_accuracy:.3f} across {self.folds} held-out {self.across} "
                 f"(accuracy {self.accuracy:.3f}; chance {self.chance:.2f})",
                 " " * width + "".join(f"{c[:9]:>10}" for c in self.classes) + "   recall"]
        for c, row in zip(self.classes, self.confusion):
            lines.append(f"{c:<{width}}" + "".join(f"{v:>10d}" for v in row) + f"   {self.recall[c]:.3f}")
        return "\n".join(lines + [f"warning: {w}" for w in self.warnings])


def _check(X: np.ndarray, y: np.ndarray, appearance: np.ndarray | None = None):
    """Validated (X, y, appearance): named features, labels and, if given, the network's (n, 7) probabilities."""
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y).astype(str)
    if X.ndim != 2 or X.shape[1] != len(FEATURE_NAMES) or len(X) != len(y):
        raise InvalidInputError(f"features must be (n, {len(FEATURE_NAMES)}) with one label each, got {X.shape}")
    if not np.isfinite(X).all():
        raise InvalidInputError("calibration features contain NaN or infinite values")
    if appearance is not None:
        appearance = np.asarray(appearance, dtype=np.float64)
        if appearance.shape != (len(X), N_APPEARANCE) or not np.isfinite(appearance).all():
            raise InvalidInputError(f"appearance must be (n, {N_APPEARANCE}) finite values, one row per frame, "
                                    f"got {appearance.shape}")
    unknown = sorted(set(y) - set(CLASSES))
    if unknown:
        raise InvalidInputError(f"unknown expression labels {unknown}; expected {list(CLASSES)}")
    present, counts = np.unique(y, return_counts=True)
    if len(present) < 2:
        raise InvalidInputError("calibration needs frames of at least two expressions")
    if counts.min() < 3:
        raise InvalidInputError(f"calibration needs at least 3 frames per expression; "
                                f"'{present[counts.argmin()]}' has {counts.min()}")
    return X, y, appearance


def design(X: np.ndarray, appearance: np.ndarray | None = None) -> np.ndarray:
    """What the SVC sees: the AU measures, then (if given) the network's probabilities, weighted."""
    A = to_au(X)
    if appearance is None:
        return A
    return np.hstack([A, APPEARANCE_WEIGHT * np.asarray(appearance, dtype=np.float64).reshape(len(A), -1)])


def _estimator_bases():
    # scikit-learn is imported lazily everywhere else; the estimator class needs its bases at definition
    from sklearn.base import BaseEstimator, ClassifierMixin

    return ClassifierMixin, BaseEstimator


class ExpressionSVC(*_estimator_bases()):
    """scikit-learn estimator: libsvm's SVC with Platt probabilities (the paper's LIBSVM classifier).

    ``__init__`` only stores the hyper-parameters; ``fit`` validates and sets ``classes_``, ``svm_`` (the
    libsvm model) and ``proba_``: libsvm's probability formulas on that model in numpy (``libsvm_proba``),
    which give ``svm_.predict_proba``'s numbers in a fraction of its per-call time on one frame.
    The fixed ``random_state`` makes the Platt fit, and so a refit on the same data, reproducible.
    ``class_weight`` reweights the probabilities too (``reweighted``); ``upright`` turns over Platt
    sigmoids that came out decreasing (``LibsvmProbabilities.from_svc``). ``predict`` and
    ``predict_proba`` then differ from ``svm_``'s, on purpose.
    """

    def __init__(self, C: float = 2.0, gamma: float = 1.0, random_state: int = 0, class_weight=None,
                 upright: bool = False):
        self.C = C
        self.gamma = gamma
        self.random_state = random_state
        self.class_weight = class_weight
        self.upright = upright

    def fit(self, X, y):
        """Fit on X (n, n_features) and labels y (n,); returns self."""
        from sklearn.svm import SVC
        from sklearn.utils.multiclass import check_classification_targets
        from sklearn.utils.validation import check_X_y

        X, y = check_X_y(X, y)
        check_classification_targets(y)
        self.svm_ = SVC(C=self.C, kernel="rbf", gamma=self.gamma, probability=True, class_weight=self.class_weight,
                        random_state=self.random_state).fit(X, y)
        self.proba_ = LibsvmProbabilities.from_svc(self.svm_, upright=self.upright)
        self.classes_ = self.svm_.classes_
        self.class_factor_ = None
        if self.class_weight is not None:
            from sklearn.utils.class_weight import compute_class_weight

            self.class_factor_ = compute_class_weight(self.class_weight, classes=self.classes_, y=y)
        self.n_features_in_ = X.shape[1]
        return self

    def _checked(self, X):
        from sklearn.utils.validation import check_array, check_is_fitted

        check_is_fitted(self)
        checked = check_array(X, dtype=np.float64)
        if checked.shape[1] != self.n_features_in_:
            raise ValueError(f"X has {checked.shape[1]} features, but ExpressionSVC is expecting "
                             f"{self.n_features_in_} features as input")
        return checked

    def predict_proba(self, X):
        """Probabilities (n, n_classes) in ``classes_`` order (libsvm's, ``svm_.predict_proba``), reweighted
        by the class weights (``reweighted``) when there are any."""
        X = self._checked(X)                  # first: unfitted raises NotFittedError, not AttributeError
        return reweighted(self.proba_(X), self.class_factor_)

    def predict(self, X):
        """Labels (n,): the most probable class.

        The argmax of the Platt probabilities, not libsvm's vote: the two can disagree near a boundary,
        and the probabilities are what the temporal filter and the label use.
        """
        probabilities = self.predict_proba(X)
        return self.classes_[probabilities.argmax(axis=1)]

    def decision_function(self, X):
        """Log-probabilities (n, n_classes), or the log-odds of ``classes_[1]`` (n,) for two classes.

        Derived from the probabilities rather than libsvm's one-vs-one votes, so that predict,
        predict_proba and decision_function always agree on the winning class.
        """
        log_p = np.log(np.clip(self.predict_proba(X), 1e-300, None))
        if log_p.shape[1] == 2:
            return log_p[:, 1] - log_p[:, 0]
        return log_p


def build_svc(C: float | None = None, balanced: bool = True) -> ExpressionSVC:
    """The per-user classifier with the project's hyper-parameters (``C`` from ``select_C`` if given).

    ``balanced``: class weights inversely proportional to the class sizes, so a long neutral recording
    does not teach the SVC to say neutral (issue 19: 192 neutral frames against 3-15 of the others), and
    upright Platt sigmoids (both from schema 5 on; older files load without, as they were made).
    """
    return ExpressionSVC(C=SVC_PARAMS["C"] if C is None else float(C), gamma=SVC_PARAMS["gamma"],
                         class_weight="balanced" if balanced else None, upright=balanced)


def balanced_accuracy(truth, predicted) -> float:
    """Mean recall over the classes present in ``truth``."""
    truth, predicted = np.asarray(truth), np.asarray(predicted)
    return float(np.mean([np.mean(predicted[truth == c] == c) for c in np.unique(truth)]))


def take_groups(y: np.ndarray, takes: np.ndarray | None = None,
                parts: int = PARTS_OF_ONE_TAKE) -> tuple[np.ndarray, str]:
    """Validation groups (n,) ints and "takes" or "parts": fold k holds out the k-th take of every class.

    ``takes`` (n,) says which recording each frame belongs to (None: one per class). A class with two or
    more takes numbers them 0, 1, ... in order of appearance; a class with one take is cut into ``parts``
    consecutive parts instead (frames in recording order), which are closer in time than real takes.
    Why groups and not shuffled folds: neighbouring frames of one take are near copies, so a shuffled
    fold tests on frames it has all but seen (issue 19: 98.7% on labels that were only the time in a clip).
    """
    y = np.asarray(y)
    takes = np.zeros(len(y), int) if takes is None else np.asarray(takes)
    groups = np.zeros(len(y), int)
    across = "takes"
    for label in np.unique(y):
        rows = np.where(y == label)[0]
        _, first, ranks = np.unique(takes[rows], return_index=True, return_inverse=True)
        if len(first) >= 2:
            order = np.argsort(np.argsort(first))            # takes numbered in order of appearance
            groups[rows] = order[ranks]
        else:
            across = "parts"
            k = max(1, min(parts, len(rows)))
            groups[rows] = np.arange(len(rows)) * k // len(rows)
    return groups, across


def _compensate(X, y, head_pose, others=()):
    """(X, *others) with the pose part removed by a compensation fitted on (X, y, head_pose) alone."""
    if head_pose is None:
        return (X, *[x for x, _ in others])
    fit = fit_pose_compensation(X, y, head_pose)
    return (fit.apply(X, head_pose), *[fit.apply(x, pose) for x, pose in others])


def select_C(X: np.ndarray, y: np.ndarray, folds: int = PARTS_OF_ONE_TAKE, appearance: np.ndarray | None = None,
             head_pose: np.ndarray | None = None, takes: np.ndarray | None = None, balanced: bool = True) -> float:
    """The smallest of ``C_CHOICES`` whose balanced accuracy across held-out takes is within ``C_TOLERANCE``
    of the best.

    X are named features (n, n_features), uncompensated when ``head_pose`` (n, 3) is given: the pose
    compensation is fitted inside each training split, as the C it is chosen with; ``appearance`` the
    network's (n, 7) probabilities or None; ``takes`` (n,) the recording of each frame (``take_groups``;
    ``folds`` parts per single take). Deterministic for given data.
    """
    X, y, appearance = _check(X, y, appearance)
    return _select_C(X, y, folds, appearance, head_pose, takes, balanced)


def _select_C(X, y, folds, appearance, head_pose, takes, balanced) -> float:
    """``select_C`` on checked data (inside a fold a class may have fewer frames than a calibration needs)."""
    from sklearn.svm import SVC

    groups, _ = take_groups(y, takes, folds)
    predicted = {C: np.empty(len(y), dtype=y.dtype) for C in C_CHOICES}
    for g in np.unique(groups):
        test, train = groups == g, groups != g
        if len(np.unique(y[train])) < 2:
            continue
        X_train, X_test = _compensate(X[train], y[train], None if head_pose is None else head_pose[train],
                                      [(X[test], None if head_pose is None else head_pose[test])])
        Z_train = design(X_train, None if appearance is None else appearance[train])
        Z_test = design(X_test, None if appearance is None else appearance[test])
        for C in C_CHOICES:
            # libsvm's vote, no Platt fit: the ranking of C is what matters here, and it is 5x faster
            svc = SVC(C=C, kernel="rbf", gamma=SVC_PARAMS["gamma"], class_weight="balanced" if balanced else None)
            predicted[C][test] = svc.fit(Z_train, y[train]).predict(Z_test)
    scores = [balanced_accuracy(y, predicted[C]) for C in C_CHOICES]
    best = max(scores)
    return next(C for C, score in zip(C_CHOICES, scores) if score >= best - C_TOLERANCE)


def reweighted(p: np.ndarray, factor: np.ndarray | None) -> np.ndarray:
    """Platt probabilities (n, k) times the class weights ``factor`` (k,), renormalised (None: unchanged).

    Why: class weights move the SVC's boundary, but Platt's sigmoids are then fitted on the training frames
    as they are, so they bring the class sizes back as a prior and the argmax says neutral again after a
    long neutral recording. Weighting class c by w_c is a prior proportional to n_c w_c; multiplying the
    posterior by w_c gives the posterior under that prior: with balanced weights (w_c ~ 1 / n_c), as if
    every expression had been recorded equally long.
    """
    if factor is None:
        return p
    q = p * factor
    return q / np.maximum(q.sum(axis=1, keepdims=True), 1e-300)


def _fold_predictions(X_train, y_train, X_test, appearance=None, head_pose=None, takes=None, C=None,
                      balanced=True, folds=PARTS_OF_ONE_TAKE):
    """Labels of the test frames from a model built on the training frames alone (compensation and C too).

    ``appearance``, ``head_pose``: (train, test) pairs or None; ``takes``: the training frames' takes.
    """
    A_train, A_test = appearance if appearance is not None else (None, None)
    P_train, P_test = head_pose if head_pose is not None else (None, None)
    if C is None:
        C = _select_C(X_train, y_train, folds, A_train, P_train, takes, balanced)
    Xc_train, Xc_test = _compensate(X_train, y_train, P_train, [(X_test, P_test)])
    model = build_svc(C, balanced).fit(design(Xc_train, A_train), y_train)
    return model.predict(design(Xc_test, A_test))


def _report(y, predicted, folds, across, alike_pairs=()) -> CalibrationReport:
    """The report of held-out predictions, with its warnings."""
    from sklearn.metrics import confusion_matrix

    classes = tuple(c for c in CLASSES if c in set(y))
    confusion = confusion_matrix(y, predicted, labels=list(classes))
    recall = {c: float(confusion[i, i] / max(confusion[i].sum(), 1)) for i, c in enumerate(classes)}
    share = confusion / np.maximum(confusion.sum(axis=1, keepdims=True), 1)
    alike = [(a, b) for i, a in enumerate(classes) for j, b in enumerate(classes)
             if i < j and (share[i, j] + share[j, i] >= ALIKE_CONFUSION or (a, b) in alike_pairs)]
    weak = [c for c, r in recall.items() if r < WARN_RECALL]
    warnings = [f"'{c}' is recognised in only {recall[c]:.0%} of its held-out frames (< {WARN_RECALL:.0%}); "
                f"record it again, more distinctly" for c in weak]
    warnings += [f"'{a}' and '{b}' look alike (mistaken for each other, or the same recording): record them "
                 f"again, each its own way" for a, b in alike]
    if across == "parts":
        warnings.append("some expression was recorded in one take: it was validated across parts of that one "
                        "recording, which is optimistic; record each expression in two or more takes")
    for w in warnings:
        log.warning(w)
    report = CalibrationReport(classes, float(np.mean(predicted == y)), recall, confusion, folds, warnings,
                               balanced_accuracy(y, predicted), across, weak, alike)
    return report


def cross_validate(X: np.ndarray, y: np.ndarray, folds: int = PARTS_OF_ONE_TAKE, C: float | None = None,
                   appearance: np.ndarray | None = None, head_pose: np.ndarray | None = None,
                   takes: np.ndarray | None = None, balanced: bool = True) -> CalibrationReport:
    """Held-out predictions across takes -> balanced accuracy, recall per class and the confusion matrix.

    Each fold leaves whole takes out (``take_groups``: ``takes`` (n,) per frame, or ``folds`` consecutive
    parts of a class recorded once) and builds everything from the other takes: the pose compensation
    (when ``head_pose`` (n, 3) is given; X uncompensated), C (an inner split of the training takes, unless
    ``C`` is given) and the SVC. So the figure is that of a new take, as the user will make live.
    The neutral reference is fixed here (X are already features); ``calibrate`` refits it per fold too.
    """
    X, y, appearance = _check(X, y, appearance)
    groups, across = take_groups(y, takes, folds)
    predicted = np.empty(len(y), dtype=y.dtype)
    for g in np.unique(groups):
        test, train = groups == g, groups != g
        predicted[test] = _fold_predictions(
            X[train], y[train], X[test], None if appearance is None else (appearance[train], appearance[test]),
            None if head_pose is None else (head_pose[train], head_pose[test]),
            None if takes is None else np.asarray(takes)[train], C, balanced, folds)
    return _report(y, predicted, len(np.unique(groups)), across)


class UserClassifier:
    """The per-user model: the neutral reference, the training features, and the SVC fitted on them.

    ``X`` (n, n_features) named features, ``y`` (n,) labels, ``appearance`` (n, 7) the expression network's
    probabilities of the same frames (None: a geometry-only model, as files from before the network) and
    ``head_pose`` (n, 3) their head poses in degrees relative to the neutral (None: no pose compensation, as
    files from before schema 4) are kept: they are what is saved (see ``persist.py``). The SVC sees
    ``design(compensated X, appearance)``, the pose part of the features removed (``pose_compensation.py``).
    ``C`` None = chosen by ``select_C``. ``crop_shifts`` is the tracker setting the landmarks were taken
    with (``FaceTracker(crop_shifts=...)``): frames to classify must be tracked the same way, since one
    crop and the average of two place the points slightly differently; ``ExpressionAnalyzer`` follows it.
    ``takes`` (n,) the recording of each frame, for choosing C across takes (None: one per class).
    ``balanced`` (files from schema 5 on): class weights balanced and the class sizes divided out of the
    probabilities, so a long neutral recording does not bias the label; older files load unbalanced.
    """

    def __init__(self, neutral: Neutral, X: np.ndarray, y: np.ndarray, C: float | None = None,
                 appearance: np.ndarray | None = None, crop_shifts: tuple[float, ...] = CROP_SHIFTS,
                 head_pose: np.ndarray | None = None, takes: np.ndarray | None = None, balanced: bool = True):
        self.neutral = neutral
        self.crop_shifts = tuple(float(v) for v in crop_shifts)
        self.X, self.y, self.appearance = _check(X, y, appearance)
        self.head_pose = None if head_pose is None else check_head_pose(head_pose, len(self.X))
        self.compensation: PoseCompensation | None = None
        if self.head_pose is not None:
            self.compensation = fit_pose_compensation(self.X, self.y, self.head_pose)
        self.compensated_X = self._compensated(self.X, self.head_pose)
        self.balanced = bool(balanced)
        self.C = (select_C(self.X, self.y, appearance=self.appearance, head_pose=self.head_pose, takes=takes,
                           balanced=self.balanced) if C is None else float(C))
        self.model = build_svc(self.C, self.balanced).fit(design(self.compensated_X, self.appearance), self.y)
        self.classes_ = tuple(self.model.classes_)
        self._columns = [CLASSES.index(c) for c in self.classes_]

    @property
    def uses_appearance(self) -> bool:
        """Whether each frame also needs the expression network's probabilities."""
        return self.appearance is not None

    @property
    def uses_head_pose(self) -> bool:
        """Whether each frame also needs its head pose (the features are pose-compensated)."""
        return self.compensation is not None

    def _compensated(self, X: np.ndarray, head_pose: np.ndarray | None) -> np.ndarray:
        if self.compensation is None:
            return np.asarray(X, dtype=np.float64)
        if head_pose is None:
            raise InvalidInputError("this calibration compensates the head pose: pass each frame's head pose")
        return self.compensation.apply(X, head_pose)

    def _design(self, X: np.ndarray, appearance: np.ndarray | None, head_pose: np.ndarray | None) -> np.ndarray:
        if self.uses_appearance and appearance is None:
            raise InvalidInputError("this calibration uses the expression network: pass its probabilities")
        return design(self._compensated(X, head_pose), appearance if self.uses_appearance else None)

    def predict_proba(self, X: np.ndarray, appearance: np.ndarray | None = None,
                      head_pose: np.ndarray | None = None) -> np.ndarray:
        """Probabilities (n, 5) in ``CLASSES`` order; classes not calibrated get 0.

        ``appearance`` (n, 7) is needed when ``uses_appearance``, ``head_pose`` (n, 3) degrees (pitch, yaw,
        roll, as ``FrameAnalysis.head_euler``) when ``uses_head_pose``.
        """
        # straight to the fitted probability model: the design matrix is built here, so scikit-learn's input
        # checks in ExpressionSVC.predict_proba (~0.04 ms a call, a frame's whole SVC costs ~0.02) are skipped
        p = reweighted(self.model.proba_(self._design(X, appearance, head_pose)), self.model.class_factor_)
        out = np.zeros((len(p), len(CLASSES)))
        out[:, self._columns] = p
        return out

    def decision_function(self, X: np.ndarray, appearance: np.ndarray | None = None,
                          head_pose: np.ndarray | None = None) -> np.ndarray:
        """The SVC's decision values (deterministic for a given fit), used to check reloads."""
        return self.model.decision_function(self._design(X, appearance, head_pose))


class CalibrationRefused(InvalidInputError):
    """The recorded expressions cannot be told apart across takes; ``report`` says how it scored."""

    def __init__(self, message: str, report: CalibrationReport):
        super().__init__(message)
        self.report = report


def _frame_keys(frames: np.ndarray) -> set[bytes]:
    return {np.round(f, 2).tobytes() for f in frames}


def _duplicated(landmarks: dict, labels) -> list[tuple[str, str]]:
    """Pairs of classes that share most of their frames (the same recording given for both)."""
    keys = {label: _frame_keys(np.asarray(landmarks[label]).reshape(-1, 468, 3)) for label in labels}
    return [(a, b) for i, a in enumerate(labels) for b in labels[i + 1:]
            if len(keys[a] & keys[b]) >= 0.5 * min(len(keys[a]), len(keys[b]))]


def validate_landmarks(marks: np.ndarray, y: np.ndarray, takes: np.ndarray | None = None,
                       appearance: np.ndarray | None = None, folds: int = PARTS_OF_ONE_TAKE,
                       reference: np.ndarray | None = None, duplicated=()) -> CalibrationReport:
    """Held-out test of the whole calibration: per fold, the neutral, the features, the compensation, C, the SVC.

    marks (n, 468, 3), labels y (n,), ``takes`` (n,) per frame (``take_groups``). The neutral reference is
    the mean of the *training* fold's neutral frames, unless ``reference`` (m, 468, 3) frames are given
    (a recording without neutral frames, for the bench). Nothing of a held-out take is seen before its test.
    """
    y = np.asarray(y).astype(str)
    groups, across = take_groups(y, takes, folds)
    predicted = np.empty(len(y), dtype=y.dtype)
    for g in np.unique(groups):
        test, train = groups == g, groups != g
        neutral = make_neutral(reference if reference is not None else marks[train & (y == "neutral")])
        X, head_pose = measure_frames(marks, neutral)
        predicted[test] = _fold_predictions(
            X[train], y[train], X[test], None if appearance is None else (appearance[train], appearance[test]),
            (head_pose[train], head_pose[test]), None if takes is None else np.asarray(takes)[train], None, True,
            folds)
    return _report(y, predicted, len(np.unique(groups)), across, duplicated)


def calibrate(landmarks: dict, appearance: dict | None = None, folds: int = PARTS_OF_ONE_TAKE,
              crop_shifts: tuple[float, ...] = CROP_SHIFTS, takes: dict | None = None,
              refuse: bool = True) -> tuple[UserClassifier, CalibrationReport]:
    """Train the per-user model from recorded faces: (classifier, report validated across takes).

    ``landmarks`` maps each recorded label (``neutral`` among them: the features are measured against it)
    to its frames' landmarks (n, 468, 3); ``takes``, if given, maps the same labels to each frame's take
    (n,) ints (the wizard records every expression in two or more takes; without it each label is one
    take, cut into ``folds`` consecutive parts); ``appearance`` maps them to the network's (n, 7)
    probabilities; ``crop_shifts`` is the tracker setting they were taken with. The report is a held-out
    test of the same procedure on takes it did not see (``validate_landmarks``). ``refuse``: raise
    ``CalibrationRefused`` when that is near chance (nonsense labels, the same recording for every class).
    """
    if "neutral" not in landmarks:
        raise InvalidInputError("calibration needs neutral frames: the features are measured against them")
    labels = [c for c in CLASSES if c in landmarks]
    marks = np.concatenate([np.asarray(landmarks[label]).reshape(-1, 468, 3) for label in labels])
    y = np.array([label for label in labels for _ in range(len(landmarks[label]))])
    T = None if takes is None else np.concatenate([np.asarray(takes[label]).reshape(-1) for label in labels])
    if T is not None and len(T) != len(y):
        raise InvalidInputError("takes must give one take number per recorded frame")
    A = None
    if appearance is not None:
        A = np.concatenate([np.asarray(appearance[label]).reshape(-1, N_APPEARANCE) for label in labels])
    neutral = make_neutral(marks[y == "neutral"])
    X, head_pose = measure_frames(marks, neutral)
    _check(X, y, A)
    report = validate_landmarks(marks, y, T, A, folds, duplicated=_duplicated(landmarks, labels))
    if refuse and report.near_chance:
        raise CalibrationRefused(
            f"calibration refused: across takes the expressions are recognised no better than guessing "
            f"(balanced accuracy {report.balanced_accuracy:.2f}, chance {report.chance:.2f}). Record each "
            f"expression distinctly, in its own takes" + (f"; {report.alike[0][0]} and {report.alike[0][1]} "
                                                          f"look alike" if report.alike else ""), report)
    classifier = UserClassifier(neutral, X, y, appearance=A, crop_shifts=crop_shifts, head_pose=head_pose,
                                takes=T)
    return classifier, report
