"""The per-user SVC follows scikit-learn's estimator contract (STYLE.md: parametrize_with_checks)."""

from __future__ import annotations

from sklearn.utils.estimator_checks import parametrize_with_checks

from emotional_avatar.expression.calibration import ExpressionSVC

# a fitted SVC(probability=True) reloaded from a read-only memory map cannot predict probabilities
# (libsvm wants writable buffers): pickling is never used here (calibrations are JSON), so that one
# check is expected to fail
EXPECTED_FAILURES = {"check_estimators_pickle": "libsvm's predict_proba needs writable buffers; no pickle is used"}


@parametrize_with_checks([ExpressionSVC()], expected_failed_checks=lambda est: EXPECTED_FAILURES)
def test_sklearn_contract(estimator, check):
    check(estimator)
