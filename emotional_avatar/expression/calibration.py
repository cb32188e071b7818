"""Per-user expression classifier: an SVC (libsvm, as the paper) trained on the user's own frames."""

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

#: below this cross-validated recall a class is reported as unreliable (VSeeFace asks 0.95-0.98 overall)
WARN_RECALL = 0.90
# C=2 as OpenSeeFace's expression SVM. No StandardScaler and a fixed gamma: every feature is already in one
# physical unit (a fraction of the neutral's eye span), and per-feature scaling blew up features that only
# carry noise for a given person (on the sad/happy video, held-out balanced accuracy 0.53 with scaling vs 0.86).
# The SVC sees the AU measures (left/right pooled, units.py): 0.89 instead of 0.86 on that split, same elsewhere.
SVC_PARAMS = {"C": 2.0, "kernel": "rbf", "gamma": 1.0}
# C is chosen per user among these: the smallest whose cross-validated accuracy on the calibration frames is
# within C_TOLERANCE of the best. C=2 (strong regularisation) is what extrapolates best on the real videos, and
# their CV is 1.0 at every C, so they keep it; subtle expressions (the avatar's renders: brows move ~0.01 eye
# span) need a larger C, and with C=2 their Platt probabilities even invert (30 calibration renders: 0.8 held-out
# accuracy at C=2000 against 0.01 at C=2; bench/NOTES.md).
C_CHOICES = (2.0, 20.0, 200.0, 2000.0)
C_TOLERANCE = 0.01
#: the expression network's seven probabilities join the AU measures scaled by this (they span 0-1, the AU
#: measures ~0.01-0.1 eye spans; with gamma 1 a larger weight lets the network outvote the user's own
#: geometry, a smaller one leaves it unheard; bench/NOTES.md has the sweep on the videos and the renders)
APPEARANCE_WEIGHT = 0.1
N_APPEARANCE = 7


@dataclass
class CalibrationReport:
    """Cross-validated accuracy, per-class recall, confusion matrix (rows true, columns predicted)."""

    classes: tuple[str, ...]
    accuracy: float
    recall: dict[str, float]
    confusion: np.ndarray
    folds: int
    warnings: list[str] = field(default_factory=list)

    def text(self) -> str:
        """Human-readable summary with the confusion matrix."""
        width = max(len(c) for c in self.classes) + 2
        lines = [f"cross-validated accuracy {self.accuracy:.3f} ({self.folds}-fold)",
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
    """

    def __init__(self, C: float = 2.0, gamma: float = 1.0, random_state: int = 0):
        self.C = C
        self.gamma = gamma
        self.random_state = random_state

    def fit(self, X, y):
        """Fit on X (n, n_features) and labels y (n,); returns self."""
        from sklearn.svm import SVC
        from sklearn.utils.multiclass import check_classification_targets
        from sklearn.utils.validation import check_X_y

        X, y = check_X_y(X, y)
        check_classification_targets(y)
        self.svm_ = SVC(C=self.C, kernel="rbf", gamma=self.gamma, probability=True,
                        random_state=self.random_state).fit(X, y)
        self.proba_ = LibsvmProbabilities.from_svc(self.svm_)
        self.classes_ = self.svm_.classes_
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
        """Probabilities (n, n_classes) in ``classes_`` order (libsvm's, ``svm_.predict_proba``)."""
        X = self._checked(X)                  # first: unfitted raises NotFittedError, not AttributeError
        return self.proba_(X)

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


def build_svc(C: float | None = None) -> ExpressionSVC:
    """The per-user classifier with the project's hyper-parameters (``C`` from ``select_C`` if given)."""
    return ExpressionSVC(C=SVC_PARAMS["C"] if C is None else float(C), gamma=SVC_PARAMS["gamma"])


def _folds(y: np.ndarray, folds: int):
    from sklearn.model_selection import StratifiedKFold

    folds = int(min(folds, min(np.sum(y == c) for c in set(y))))
    return StratifiedKFold(n_splits=folds, shuffle=True, random_state=0)


def select_C(X: np.ndarray, y: np.ndarray, folds: int = 5, appearance: np.ndarray | None = None) -> float:
    """The smallest of ``C_CHOICES`` whose cross-validated accuracy is within ``C_TOLERANCE`` of the best.

    X are named features (n, n_features), ``appearance`` the network's (n, 7) probabilities or None;
    deterministic for given data (fixed folds and seeds).
    """
    from sklearn.model_selection import cross_val_score

    X, y, appearance = _check(X, y, appearance)
    Z, cv = design(X, appearance), _folds(y, folds)
    scores = [float(np.mean(cross_val_score(build_svc(C), Z, y, cv=cv))) for C in C_CHOICES]
    best = max(scores)
    return next(C for C, score in zip(C_CHOICES, scores) if score >= best - C_TOLERANCE)


def cross_validate(X: np.ndarray, y: np.ndarray, folds: int = 5, C: float | None = None,
                   appearance: np.ndarray | None = None) -> CalibrationReport:
    """Stratified k-fold predictions -> accuracy, recall per class and the confusion matrix.

    ``C`` None = chosen by ``select_C`` on the same frames (as ``UserClassifier`` does), so the report
    describes the classifier that is saved. Frames of one recording are strongly correlated, so this is
    optimistic; the bench tools evaluate on separate segments as well.
    """
    from sklearn.metrics import confusion_matrix
    from sklearn.model_selection import cross_val_predict

    X, y, appearance = _check(X, y, appearance)
    classes = tuple(c for c in CLASSES if c in set(y))
    cv = _folds(y, folds)
    folds = cv.n_splits
    C = select_C(X, y, appearance=appearance) if C is None else C
    predicted = cross_val_predict(build_svc(C), design(X, appearance), y, cv=cv)
    confusion = confusion_matrix(y, predicted, labels=list(classes))
    recall = {c: float(confusion[i, i] / max(confusion[i].sum(), 1)) for i, c in enumerate(classes)}
    warnings = [f"'{c}' is recognised in only {r:.0%} of its frames (< {WARN_RECALL:.0%}); "
                f"record it again, more distinctly" for c, r in recall.items() if r < WARN_RECALL]
    for w in warnings:
        log.warning(w)
    return CalibrationReport(classes, float(np.mean(predicted == y)), recall, confusion, folds, warnings)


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
    """

    def __init__(self, neutral: Neutral, X: np.ndarray, y: np.ndarray, C: float | None = None,
                 appearance: np.ndarray | None = None, crop_shifts: tuple[float, ...] = CROP_SHIFTS,
                 head_pose: np.ndarray | None = None):
        self.neutral = neutral
        self.crop_shifts = tuple(float(v) for v in crop_shifts)
        self.X, self.y, self.appearance = _check(X, y, appearance)
        self.head_pose = None if head_pose is None else check_head_pose(head_pose, len(self.X))
        self.compensation: PoseCompensation | None = None
        if self.head_pose is not None:
            self.compensation = fit_pose_compensation(self.X, self.y, self.head_pose)
        self.compensated_X = self._compensated(self.X, self.head_pose)
        self.C = select_C(self.compensated_X, self.y, appearance=self.appearance) if C is None else float(C)
        self.model = build_svc(self.C).fit(design(self.compensated_X, self.appearance), self.y)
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
        p = self.model.proba_(self._design(X, appearance, head_pose))
        out = np.zeros((len(p), len(CLASSES)))
        out[:, self._columns] = p
        return out

    def decision_function(self, X: np.ndarray, appearance: np.ndarray | None = None,
                          head_pose: np.ndarray | None = None) -> np.ndarray:
        """The SVC's decision values (deterministic for a given fit), used to check reloads."""
        return self.model.decision_function(self._design(X, appearance, head_pose))


def calibrate(landmarks: dict, appearance: dict | None = None, folds: int = 5,
              crop_shifts: tuple[float, ...] = CROP_SHIFTS) -> tuple[UserClassifier, CalibrationReport]:
    """Train the per-user model from recorded faces: (classifier, cross-validation report).

    ``landmarks`` maps each recorded label (``neutral`` among them: the features are measured against it)
    to its frames' landmarks (n, 468, 3); ``appearance``, if given, maps the same labels to the network's
    (n, 7) probabilities of those frames; ``crop_shifts`` is the tracker setting they were taken with.
    The model compensates the head pose (learnt from these frames). Used by the ``calibrate`` command
    and the calibration wizard.
    """
    if "neutral" not in landmarks:
        raise InvalidInputError("calibration needs neutral frames: the features are measured against them")
    labels = [c for c in CLASSES if c in landmarks]
    neutral = make_neutral(np.asarray(landmarks["neutral"]))
    X, head_pose = measure_frames(np.concatenate([np.asarray(landmarks[label]).reshape(-1, 468, 3)
                                                  for label in labels]), neutral)
    y = np.array([label for label in labels for _ in range(len(landmarks[label]))])
    A = None
    if appearance is not None:
        A = np.concatenate([np.asarray(appearance[label]).reshape(-1, N_APPEARANCE) for label in labels])
    classifier = UserClassifier(neutral, X, y, appearance=A, crop_shifts=crop_shifts, head_pose=head_pose)
    # the report describes the saved model: its C, on its pose-compensated features
    report = cross_validate(classifier.compensated_X, y, folds, C=classifier.C, appearance=A)
    return classifier, report
