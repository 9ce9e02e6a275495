"""The ensemble error of K replicas (analysis/replicas.py) covers the true
mean about 68 % of the time: on synthetic AR(1) series of known mean, with
the replicas' own errors from the blocking analysis every run uses, for small
and large K; and still when the own errors are too small (then the spread
takes over)."""
import math

import numpy as np
import pytest
from scipy.signal import lfilter

from analysis import replicas
from timeseries import errors

TRIALS = 400
#: Three binomial standard errors of a 68.27 % coverage over TRIALS trials.
BAND = 3 * math.sqrt(0.6827 * 0.3173 / TRIALS)


def ar1_replicas(rng, K, n=1024, phi=0.8):
    """K independent stationary AR(1) series of mean 0 (unit innovations)."""
    e = rng.normal(size=(K, n))
    e[:, 0] /= math.sqrt(1 - phi * phi)   # start in the stationary distribution
    return lfilter([1.0], [1.0, -phi], e, axis=1)


def replica_summary(series):
    """Each replica's mean, own error and number of blocks, as a run reports
    them (timeseries.errors.mean_error)."""
    out = [errors.mean_error(x) for x in series]
    means = [m for m, _, _, _ in out]
    errs = [e for _, e, _, _ in out]
    blocks = [x.shape[0] // size for x, (_, _, size, _) in zip(series, out)]
    return means, errs, blocks


def coverage(K, own_error_scale=1.0, seed=0):
    rng = np.random.default_rng(seed)
    covered, how = 0, {}
    for _ in range(TRIALS):
        means, errs, blocks = replica_summary(ar1_replicas(rng, K))
        mean, error, method = replicas.ensemble(means, np.array(errs) * own_error_scale, blocks)
        covered += abs(mean) <= error
        how[method] = how.get(method, 0) + 1
    return covered / TRIALS, how


def test_student_t_points():
    assert replicas.student_t_one_sigma(1) == pytest.approx(1.8373, abs=1e-3)
    assert replicas.student_t_one_sigma(1e6) == pytest.approx(1.0, abs=1e-4)
    assert replicas.student_t_one_sigma(math.inf) == 1.0


@pytest.mark.parametrize("K", [2, 4, 16])
def test_the_ensemble_error_covers_the_true_mean_68_percent_of_the_time(K):
    found, how = coverage(K, seed=K)
    assert abs(found - 0.6827) < BAND, (found, how)
    assert how.get("pooled", 0) > 0.8 * TRIALS, how   # honest own errors are kept


@pytest.mark.parametrize("K", [8, 16])
def test_too_small_own_errors_give_way_to_the_spread(K):
    """Own errors at half their true size (a quarter of the variance): the
    spread disagrees with them, is used instead, and the coverage holds."""
    found, how = coverage(K, own_error_scale=0.5, seed=100 + K)
    assert how.get("spread", 0) > 0.8 * TRIALS, how
    assert abs(found - 0.6827) < BAND + 0.03, (found, how)


def test_the_own_errors_alone_would_not_cover():
    """The same too-small errors, pooled without the check, cover far less
    (the check above is what keeps the coverage)."""
    rng = np.random.default_rng(7)
    covered = 0
    for _ in range(TRIALS):
        means, errs, _ = replica_summary(ar1_replicas(rng, 8))
        covered += abs(np.mean(means)) <= 0.5 * math.sqrt(np.mean(np.square(errs)) / 8)
    assert covered / TRIALS < 0.5


def test_one_replica_keeps_its_own_error_and_nan_replicas_are_left_out():
    assert replicas.ensemble([1.5], [0.1], [20]) == (1.5, 0.1, "own")
    mean, error, how = replicas.ensemble([1.0, np.nan, 3.0], [0.5, 0.5, 0.5], [16, 16, 16])
    assert mean == 2.0 and how in ("pooled", "spread") and error > 0
    assert math.isnan(replicas.ensemble([np.nan], [0.1], [10])[0])
    # no own errors (too few blocks): the spread alone, with Student's t
    mean, error, how = replicas.ensemble([1.0, 3.0], [np.nan, np.nan], [1, 1])
    assert how == "spread" and error == pytest.approx(1.8373 * math.sqrt(2.0 / 2), rel=1e-3)
