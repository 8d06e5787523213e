"""The aggregate scores of `ductile experiment` (core/util/stats.cpp) against the rliable package on the
same score matrices: the mean and IQM exactly, the stratified bootstrap's 95 % intervals within
their Monte Carlo error. rliable comes from PyPI (scripts/bootstrap.sh test installs it into the
test venv); where it is not importable the comparison is skipped, except in that venv."""

import os

import numpy as np
import pytest

from ductile import _ductile

try:
    from rliable import library as rly
    from rliable import metrics
except ImportError:  # pragma: no cover - depends on the venv
    rly = None

needs_rliable = pytest.mark.skipif(
    rly is None and not os.environ.get("DUCTILE_EXPECT_INSTALLED"), reason="rliable is not installed"
)

REPS = 20000


def matrices():
    rng = np.random.default_rng(7)
    # seeds x goals: successes (0/1) of 5 seeds on 20 goals, and final distances
    yield (rng.random((5, 20)) < 0.7).astype(float)
    yield rng.gamma(2.0, 0.02, size=(5, 20))
    yield np.array([[1, 0, 1, 1], [0, 0, 1, 1], [1, 1, 1, 0.0]])


@needs_rliable
@pytest.mark.parametrize("task_bootstrap", [False, True])
def test_mean_iqm_and_intervals_equal_rliables(task_bootstrap):
    assert rly is not None, "rliable must be installed in the test venv (scripts/bootstrap.sh test)"
    for scores in matrices():
        np.random.seed(0)  # rliable's resampling draws from numpy's global generator
        point, interval = rly.get_interval_estimates(
            {"x": scores},
            lambda s: np.array([metrics.aggregate_mean(s), metrics.aggregate_iqm(s)]),
            reps=REPS,
            task_bootstrap=task_bootstrap,
        )
        for k, stat in enumerate(("mean", "iqm")):
            p, lo, hi = _ductile.aggregate_scores(scores.tolist(), stat, REPS, 1, task_bootstrap)
            assert p == pytest.approx(point["x"][k], abs=1e-12), stat
            # Monte Carlo error of a 2.5 % quantile of 20,000 resamples, scaled by the spread
            tol = 0.02 * max(1e-9, float(interval["x"][1][k] - interval["x"][0][k])) + 0.01 * float(np.ptp(scores))
            assert lo == pytest.approx(interval["x"][0][k], abs=tol), (stat, task_bootstrap)
            assert hi == pytest.approx(interval["x"][1][k], abs=tol), (stat, task_bootstrap)


def test_bad_matrices_are_refused():
    with pytest.raises(Exception, match="rows of different lengths"):
        _ductile.aggregate_scores([[1.0, 2.0], [3.0]], "mean", 10, 1, False)
    with pytest.raises(Exception, match="not mean or iqm"):
        _ductile.aggregate_scores([[1.0]], "median", 10, 1, False)
