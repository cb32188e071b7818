"""libsvm's probability estimates of a fitted scikit-learn RBF ``SVC``, recomputed in numpy.

The same numbers as ``SVC.predict_proba`` (to float rounding), without its per-call input validation and
libsvm set-up, which cost more than the arithmetic for the one row a frame brings. The steps are those of
``svm_predict_probability`` in scikit-learn's copy of libsvm (``sklearn/svm/src/libsvm/svm.cpp``): the RBF
kernel against the support vectors, the one-vs-one decision values, Platt's sigmoid per pair of classes,
then the pairwise coupling of Wu, Lin and Weng (2004, method 2). libsvm stops that coupling at a loose
tolerance (its result lies up to ~1e-3 from the exact solution), so the iteration itself is reproduced
step by step; scikit-learn's libsvm couples two classes as well.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: libsvm clips each pairwise probability to [MIN_PROB, 1 - MIN_PROB]
MIN_PROB = 1e-7


@dataclass(frozen=True)
class LibsvmProbabilities:
    """A fitted SVC's probability model; call it on rows X (n, n_features) for (n, n_classes) probabilities.

    ``pair_coef`` (n_pairs, n_sv) holds each one-vs-one decision function's weights of the kernel values
    (zero for the support vectors of other classes); pairs in libsvm's order (0, 1), (0, 2), ..., (1, 2), ...
    ``intercept`` is libsvm's -rho per pair, ``prob_a`` and ``prob_b`` its Platt parameters.
    """

    support_vectors: np.ndarray
    pair_coef: np.ndarray
    intercept: np.ndarray
    prob_a: np.ndarray
    prob_b: np.ndarray
    gamma: float
    n_classes: int

    @classmethod
    def from_svc(cls, svc, upright: bool = False) -> "LibsvmProbabilities":
        """From a fitted ``sklearn.svm.SVC(kernel="rbf", gamma=<number>, probability=True)``.

        ``upright``: a pair whose Platt sigmoid came out decreasing (``probA > 0``: the larger the SVC's
        decision value for class i, the *less* likely i) gets its slope turned over, its size kept. Why:
        libsvm fits the sigmoid on decision values of its own internal 5-fold split; with a handful of
        frames a class (a 6-frame wizard take) those folds hold one or two frames each and the fit can
        invert, so that the probabilities contradict an SVC whose vote is right (seen: 3 of 3 folds of an
        8 + 8 frame calibration, every held-out frame right by the vote and wrong by the probabilities).
        """
        if svc.kernel != "rbf" or isinstance(svc.gamma, str) or svc.probA_.size == 0:
            raise ValueError("needs an RBF SVC with a numeric gamma, fitted with probability=True")
        k = len(svc.classes_)
        coef, intercept = svc.dual_coef_, svc.intercept_
        if k == 2:
            coef, intercept = -coef, -intercept          # scikit-learn flips libsvm's signs for two classes
        start = np.concatenate([[0], np.cumsum(svc.n_support_)])
        pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
        pair_coef = np.zeros((len(pairs), len(svc.support_vectors_)))
        for p, (i, j) in enumerate(pairs):
            # libsvm's sv_coef[j-1] weighs class i's vectors in pair (i, j), sv_coef[i] class j's
            pair_coef[p, start[i]:start[i + 1]] = coef[j - 1, start[i]:start[i + 1]]
            pair_coef[p, start[j]:start[j + 1]] = coef[i, start[j]:start[j + 1]]
        prob_a = np.array(svc.probA_, dtype=np.float64)
        if upright:
            prob_a = -np.abs(prob_a)
        return cls(np.array(svc.support_vectors_, dtype=np.float64), pair_coef,
                   np.array(intercept, dtype=np.float64), prob_a,
                   np.array(svc.probB_, dtype=np.float64), float(svc.gamma), k)

    def decision_values(self, x: np.ndarray) -> np.ndarray:
        """libsvm's one-vs-one decision values (n_pairs,) of one row x (n_features,)."""
        d = self.support_vectors - x
        kernel = np.exp(-self.gamma * np.einsum("ij,ij->i", d, d))
        return self.pair_coef @ kernel + self.intercept

    def pairwise(self, x: np.ndarray) -> list[float]:
        """Platt's P(class i | i or j) for each pair (n_pairs,), clipped as libsvm clips it."""
        fs = self.decision_values(x) * self.prob_a + self.prob_b
        return [min(max(_sigmoid(f), MIN_PROB), 1.0 - MIN_PROB) for f in fs.tolist()]

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Probabilities (n, n_classes) of rows X (n, n_features), float64 and finite (ValueError otherwise)."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.support_vectors.shape[1] or not np.isfinite(X).all():
            raise ValueError(f"expected finite rows of {self.support_vectors.shape[1]} features, got {X.shape}")
        return np.array([couple(self.pairwise(x), self.n_classes) for x in X]).reshape(len(X), self.n_classes)


def _sigmoid(f: float) -> float:
    """libsvm's ``sigmoid_predict`` of f = A * decision + B: two forms of 1 / (1 + exp(f)), each without overflow."""
    if f >= 0:
        e = math.exp(-f)
        return e / (1.0 + e)
    return 1.0 / (1.0 + math.exp(f))


def _dot(a: list[float], b: list[float]) -> float:
    total = 0.0
    for u, v in zip(a, b):        # summed left to right, as libsvm does (sum() compensates on Python 3.12+)
        total += u * v
    return total


def couple(pairwise: list[float], k: int) -> list[float]:
    """Class probabilities (k,) from the pairwise ones in libsvm's pair order: ``multiclass_probability``.

    Plain floats in libsvm's order of operations, so that its loose stopping test (``eps = 0.005 / k``)
    ends at the same iteration.
    """
    r = [[0.0] * k for _ in range(k)]
    pairs = ((i, j) for i in range(k) for j in range(i + 1, k))
    for (i, j), value in zip(pairs, pairwise):
        r[i][j], r[j][i] = value, 1.0 - value
    Q = [[0.0] * k for _ in range(k)]
    for t in range(k):
        for j in range(k):
            if j != t:
                Q[t][t] += r[j][t] * r[j][t]
                Q[t][j] = Q[j][t] if j < t else -r[j][t] * r[t][j]
    p = [1.0 / k] * k
    eps = 0.005 / k
    for _ in range(max(100, k)):
        Qp = [_dot(row, p) for row in Q]       # recomputed each iteration, as libsvm does, for accuracy
        pQp = _dot(p, Qp)
        if max(abs(q - pQp) for q in Qp) < eps:
            break
        for t, row in enumerate(Q):
            diff = (pQp - Qp[t]) / row[t]
            p[t] += diff
            grown = 1 + diff
            pQp = (pQp + diff * (diff * row[t] + 2 * Qp[t])) / grown / grown
            Qp = [(q + diff * c) / grown for q, c in zip(Qp, row)]
            p = [v / grown for v in p]
    return p
