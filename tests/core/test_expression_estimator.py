"""The per-user SVC follows scikit-learn's estimator contract (STYLE.md: parametrize_with_checks)."""

from __future__ import annotations

from sklearn.utils.estimator_checks import parametrize_with_checks

from emotional_avatar.expression.calibration import ExpressionSVC


# every check passes, pickling from a read-only memory map included: the probabilities come from numpy
# (libsvm_proba), not from libsvm's prediction, which wanted writable buffers
@parametrize_with_checks([ExpressionSVC()])
def test_sklearn_contract(estimator, check):
    check(estimator)
