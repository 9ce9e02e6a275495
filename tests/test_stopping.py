"""Tests of timeseries/equilibration.py (MSER warm-up) and
timeseries/stopping.py (target errors), on synthetic series with known
answers."""
import dataclasses

import numpy as np
import pytest

from synthetic_series import ar1
from timeseries.equilibration import (MSER_BATCH, WarmupRule, batch_means, geweke_z,
                                      mser, mser_statistic)
from timeseries.errors import mean_error
from timeseries.stopping import (BELOW_MIN_STRAIN, MAX_STRAIN, TARGETS_NOT_REACHED,
                                 TARGETS_REACHED, StoppingRule, Target, decide,
                                 targets_from_mapping)

PHI = 0.9  # AR(1) noise: relaxation time -1/ln(0.9) = 9.5 samples
NOISE_SD = 1.0 / np.sqrt(1.0 - PHI * PHI)
RELAXATION = 200.0  # samples, of the transient
AMPLITUDE = 10.0 * NOISE_SD


def batch_noise_sd(phi, batch):
    """Standard deviation of the mean of ``batch`` consecutive AR(1) values."""
    lags = np.abs(np.subtract.outer(np.arange(batch), np.arange(batch)))
    return NOISE_SD * np.sqrt(np.sum(phi ** lags)) / batch


def transient(seed, n=5000):
    """A * exp(-t / RELAXATION) on AR(1) noise."""
    noise, _ = ar1(n, PHI, np.random.default_rng(seed))
    return AMPLITUDE * np.exp(-np.arange(n) / RELAXATION) + noise


# ---- MSER


def test_mser_statistic_is_its_definition():
    y = np.random.default_rng(3).normal(size=23) + np.linspace(5, 0, 23)
    expected = [np.sum((y[d:] - y[d:].mean()) ** 2) / (23 - d) ** 2 for d in range(23)]
    assert np.allclose(mser_statistic(y), expected, rtol=1e-12, atol=1e-15)
    assert np.allclose(batch_means(np.arange(12.0), 5), [2.0, 7.0])


@pytest.mark.parametrize("seed", range(8))
def test_mser_cuts_a_transient_where_its_bias_meets_the_noise(seed):
    """MSER's minimum lies where the bias b(d) of a batch mean has fallen to
    about the noise sd s of the batch means (d MSER / d d = 0 at b^2 = s^2 +
    2 sum_{i>d} b_i^2 / k): for A exp(-t/tau), at t* = tau ln(A/s). The cut
    must fall where the bias is between 3 s and s/3, t* -+ tau ln 3."""
    s = batch_noise_sd(PHI, MSER_BATCH)
    t_star = RELAXATION * np.log(AMPLITUDE / s)
    cut = mser(transient(seed))
    assert cut.steady
    assert t_star - RELAXATION * np.log(3) <= cut.index <= t_star + RELAXATION * np.log(3)
    assert cut.index == MSER_BATCH * cut.batches


def test_mser_hardly_cuts_a_stationary_series():
    """Over 40 stationary series: every one steady, the median cut at most
    one batch, nine in ten at most ten relaxation times of the noise (a
    noise excursion at the start can look like a transient), none more than
    5 % of the series."""
    cuts = []
    for seed in range(40):
        x, _ = ar1(5000, PHI, np.random.default_rng(100 + seed))
        cut = mser(x)
        assert cut.steady
        cuts.append(cut.index)
    assert np.median(cuts) <= MSER_BATCH
    assert np.mean(np.array(cuts) <= 10 * (-1.0 / np.log(PHI))) >= 0.9
    assert max(cuts) <= 0.05 * 5000


@pytest.mark.parametrize("seed", range(4))
def test_a_trend_is_not_steady(seed):
    """A drift D over n batches of noise s: MSER ~ D^2 k / (12 n^2) + s^2 / k
    is smallest at k* = sqrt(12) s n / D kept batches, and within 25 % of
    its minimum for k in [k*/2, 2 k*] (so the noise moves the minimum that
    far: over 50 seeds, k / k* = 0.63-1.66). D = 20 noise sds: k* = 0.16 n,
    far in the second half, so the series is not steady."""
    n = 5000
    x, _ = ar1(n, PHI, np.random.default_rng(200 + seed))
    cut = mser(np.linspace(0.0, 20.0 * NOISE_SD, n) + x)
    assert not cut.steady and cut.batches > cut.bound
    batches = n // MSER_BATCH
    k_star = np.sqrt(12.0) * batch_noise_sd(PHI, MSER_BATCH) / (20.0 * NOISE_SD) * batches
    assert 0.5 * k_star <= batches - cut.batches <= 2.0 * k_star
    assert not mser(np.arange(1000.0)).steady


def test_mser_edge_cases():
    constant = mser(np.full(500, 2.5))
    assert constant.steady and constant.index == 0
    short = mser(np.zeros(5 * 19))  # fewer than MSER_MIN_BATCHES batches
    assert not short.steady and short.index == 0
    with pytest.raises(ValueError, match="max_fraction"):
        mser(np.zeros(500), max_fraction=1.0)
    with pytest.raises(ValueError, match="1-d"):
        mser(np.zeros((10, 10)))


# ---- the warm-up rule


def test_warmup_ends_at_the_steady_state_between_bounds():
    x = transient(0)
    strain = 0.01 * np.arange(1, x.size + 1)
    cut = mser(x)
    rule = WarmupRule(min_strain=1.0, max_strain=100.0)
    early = rule.decide(strain[:50], {"p": x[:50]})
    assert not early.done and early.reason == "below min strain"
    # While the transient fills the searchable half, MSER's minimum is at the bound.
    assert rule.decide(strain[:600], {"p": x[:600]}).reason == "not steady"
    done = rule.decide(strain, {"p": x})
    assert done.done and done.reason == "steady" and done.unsteady == ()
    assert done.discard == cut.index and done.discarded_strain == strain[cut.index - 1]
    assert done.record() == {"warmup_reason": "steady",
                             "warmup_discarded_samples": cut.index,
                             "warmup_discarded_strain": strain[cut.index - 1]}
    # A floor later than the transient: everything up to it is discarded.
    floored = WarmupRule(min_strain=20.0, max_strain=100.0).decide(strain, {"p": x})
    assert floored.done and floored.discard >= int(np.searchsorted(strain, 20.0, "right"))
    # Several observables: the latest truncation; a drifting one is not steady.
    drift = np.linspace(0.0, 40.0, x.size)
    both = rule.decide(strain, {"p": x, "e": 2 * x + 1})
    assert both.discard == max(both.truncations.values())
    stuck = rule.decide(strain, {"p": x, "e": drift})
    assert not stuck.done and stuck.unsteady == ("e",)
    # At max strain the warm-up ends anyway, discarding everything so far.
    forced = WarmupRule(0.0, 30.0).decide(strain[:3000], {"p": x[:3000], "e": drift[:3000]})
    assert forced.done and forced.reason == "max strain"
    assert forced.discard == 3000 and forced.discarded_strain == strain[2999]


@pytest.mark.parametrize("seed", range(6))
def test_a_loop_checking_often_ends_the_warmup_after_the_transient(seed):
    """Checked every 50 samples from the start, the warm-up ends neither
    inside the transient while it still looks like noise (the drift test),
    nor much later than where MSER cuts the whole series: the cut falls where
    the bias is between 4 s and s/3. A shorter series is cut a little
    earlier (MSER's minimum depends on the length), hence 4 s, not 3 s."""
    s = batch_noise_sd(PHI, MSER_BATCH)
    x = transient(seed)
    strain = 0.01 * np.arange(1, x.size + 1)
    rule = WarmupRule(min_strain=0.0, max_strain=1e3)
    for n in range(50, x.size + 1, 50):
        decision = rule.decide(strain[:n], {"p": x[:n]})
        if decision.done:
            break
    assert decision.reason == "steady"
    low = RELAXATION * np.log(AMPLITUDE / (4 * s))
    assert low <= decision.discard <= RELAXATION * np.log(3 * AMPLITUDE / s)
    assert abs(decision.drift_z["p"]) <= rule.z_max


def test_geweke_z_is_a_standard_normal_without_drift():
    z = np.array([geweke_z(ar1(4000, PHI, np.random.default_rng(400 + seed))[0])
                  for seed in range(100)])
    assert np.isnan(z).sum() <= 5  # a few series too short for a reliable error
    assert abs(np.nanmean(z)) < 0.3 and 0.8 < np.nanstd(z) < 1.2
    assert np.isnan(geweke_z(np.zeros(10) + np.arange(10.0)))  # too short


def test_the_drift_test_sees_what_mser_does_not():
    """A drift of 2.2 noise sds over 4000 samples is below what MSER can see
    (about 7 batch-noise sds, module docstring): MSER calls every series
    steady. Blocking finds no plateau, or Geweke's z is large: the warm-up
    rule says "not steady" for at least 10 of 12."""
    rule, strain = WarmupRule(0.0, 1e4), np.arange(1.0, 4001.0)
    reasons = []
    for seed in range(12):
        x = ar1(4000, PHI, np.random.default_rng(20 + seed))[0] + np.linspace(5.0, 0.0, 4000)
        assert mser(x).steady
        reasons.append(rule.decide(strain, {"x": x}).reason)
    assert reasons.count("not steady") >= 10, reasons


def test_warmup_rule_rejects_bad_input():
    with pytest.raises(ValueError, match="min_strain <= max_strain"):
        WarmupRule(5.0, 1.0)
    with pytest.raises(ValueError, match="series 'p' has shape"):
        WarmupRule(0.0, 1.0).decide(np.arange(10.0), {"p": np.zeros(9)})


# ---- the stopping rule


def test_the_target_is_declared_reached_where_the_analytic_error_reaches_it():
    """AR(1), phi = 0.9: the error of the mean of n samples is 10/sqrt(n), so
    a target of 0.1 needs n* = 10^4 samples. A loop checking every n*/50
    samples stops each run within a factor 2 of n*, and at a median within
    20 % of it (the blocking error itself is uncertain by ~1/sqrt(2 n_B))."""
    target, strain_per_sample = 0.1, 0.01
    n_star = (10.0 / target) ** 2
    rule = StoppingRule({"x": target}, min_strain=0.0, max_strain=1e6)
    ratios = []
    for seed in range(12):
        x, _ = ar1(int(3 * n_star), PHI, np.random.default_rng(300 + seed))
        for n in range(int(n_star) // 50, x.size + 1, int(n_star) // 50):
            decision = rule.decide_means(n * strain_per_sample, {"x": x[:n]})
            if decision.stop:
                break
        assert decision.reason == TARGETS_REACHED
        progress = decision.progress["x"]
        assert progress.reliable and progress.upper <= target == progress.allowed
        ratios.append(decision.strain / (n_star * strain_per_sample))
    assert all(0.5 <= r <= 2.0 for r in ratios), ratios
    assert 0.8 <= np.median(ratios) <= 1.2, ratios


def test_strain_bounds_are_respected():
    x, _ = ar1(4000, PHI, np.random.default_rng(7))
    estimate = {"x": mean_error(x)}  # error about 10/sqrt(4000) = 0.16
    easy, impossible = [Target("x", error=10.0)], [Target("x", error=1e-6)]
    assert decide(5.0, 4000, estimate, easy, 10.0, 20.0).reason == BELOW_MIN_STRAIN
    assert not decide(5.0, 4000, estimate, easy, 10.0, 20.0).stop
    assert decide(10.0, 4000, estimate, easy, 10.0, 20.0).reason == TARGETS_REACHED
    going = decide(15.0, 4000, estimate, impossible, 10.0, 20.0)
    assert not going.stop and going.reason == TARGETS_NOT_REACHED
    capped = decide(20.0, 4000, estimate, impossible, 10.0, 20.0)
    assert capped.stop and capped.reason == MAX_STRAIN
    assert capped.record()["x_target_met"] == 0
    assert capped.record()["x_error_achieved"] == estimate["x"][1]


def test_an_unreliable_error_never_stops_a_run():
    """A series much shorter than its correlation time: the blocking error is
    far too small and flagged unreliable; a target it seems to meet is not."""
    x, true_error = ar1(400, 0.999, np.random.default_rng(8))
    value, error, block, reliable = mean_error(x)
    assert not reliable and error < true_error / 3
    decision = decide(1.0, 400, {"x": (value, error, block, reliable)},
                      [Target("x", error=2 * error)], 0.0, 10.0)
    assert not decision.stop and not decision.progress["x"].met


def test_relative_targets_and_several_observables():
    estimates = {"a": (10.0, 0.09, 1, True), "b": (-2.0, 0.05, 1, True),
                 "c": (1.0, 5.0, 1, True)}  # c has no target: ignored
    rule = StoppingRule({"a": {"relative": 0.01}, "b": {"error": 0.06}}, 0.0, 10.0,
                        margin=0.0)
    decision = rule.decide(1.0, 1000, estimates)
    assert decision.stop and decision.progress["a"].allowed == pytest.approx(0.1)
    worse = dict(estimates, b=(-2.0, 0.07, 1, True))
    assert rule.decide(1.0, 1000, worse).reason == TARGETS_NOT_REACHED
    # The margin: 1000 blocks raise the error by 1/sqrt(2 * 999).
    strict = dataclasses.replace(rule, margin=1.0)
    assert strict.decide(1.0, 1000, estimates).progress["a"].upper == pytest.approx(
        0.09 * (1 + 1 / np.sqrt(1998)))


def test_decisions_are_deterministic():
    x, _ = ar1(3000, PHI, np.random.default_rng(9))
    y, _ = ar1(3000, PHI, np.random.default_rng(9))
    rule = StoppingRule({"x": 0.2}, 0.0, 100.0)
    first = rule.decide_means(30.0, {"x": x})
    assert all(rule.decide_means(30.0, {"x": y}) == first for _ in range(3))
    warm = WarmupRule(0.0, 100.0)
    strain = 0.01 * np.arange(1, 3001)
    assert warm.decide(strain, {"x": x}) == warm.decide(strain, {"x": y.copy()})


def test_bad_targets_and_bounds_are_refused():
    with pytest.raises(ValueError, match="exactly one"):
        Target("x", error=0.1, relative=0.1)
    with pytest.raises(ValueError, match="positive"):
        targets_from_mapping({"x": -1.0})
    with pytest.raises(ValueError, match="expected a number"):
        targets_from_mapping({"x": {"absolute": 1.0}})
    with pytest.raises(ValueError, match="min_strain <= max_strain"):
        StoppingRule({"x": 0.1}, 10.0, 5.0)
    with pytest.raises(ValueError, match="no estimate of 'y'"):
        decide(1.0, 100, {"x": (1.0, 0.1, 1, True)}, [Target("y", error=1.0)], 0.0, 1.0)


def test_mser_agrees_with_pymbar_when_installed():
    """Optional cross-check against pymbar.timeseries.detect_equilibration
    (Chodera, J. Chem. Theory Comput. 12, 1799 (2016): the start that
    maximises the effective number of samples), which is not a dependency.
    Over the transients of test_mser_cuts_a_transient_where_its_bias_meets_the_noise
    the median cuts of both fall in that test's window, and within tau ln 3
    of each other."""
    timeseries = pytest.importorskip("pymbar.timeseries")
    s = batch_noise_sd(PHI, MSER_BATCH)
    t_star = RELAXATION * np.log(AMPLITUDE / s)
    half_width = RELAXATION * np.log(3)
    ours, theirs = [], []
    for seed in range(8):
        x = transient(seed)
        ours.append(mser(x).index)
        theirs.append(timeseries.detect_equilibration(x, nskip=MSER_BATCH)[0])
    for cuts in (ours, theirs):
        assert abs(np.median(cuts) - t_star) <= half_width, (ours, theirs)
    assert abs(np.median(ours) - np.median(theirs)) <= half_width
