"""The Gamma-method errors of analysis/errors.py cover the true mean about
68 % of the time: on AR(1) series and on a fast plus a slow AR(1) (two time
scales, the slow one 26 times longer), where Wolff's standard window alone
does not; short series are flagged unreliable; derived quantities get the
propagated error; the spread table (analysis/spread.py) on synthetic
replicas."""
import math

import numpy as np
import pytest
import xarray as xr

from analysis import errors, spread
from analysis.__main__ import main as analysis_main
from synthetic_series import ar1_batch, tau_int_of_ar1, two_scales
from timeseries import errors as blocking

TRIALS = 400
ONE_SIGMA = 0.6827
#: Three binomial standard errors of a 68.27 % coverage over TRIALS trials.
BAND = 3 * math.sqrt(ONE_SIGMA * (1 - ONE_SIGMA) / TRIALS)
#: The slow component: tau_int 1.5 and 39.5 samples, 20 % of the variance.
FAST, SLOW, SLOW_SHARE = 0.5, 1 - 1 / 40, 0.2


def coverage(x, s_taus=None, found=None):
    """Fraction of the rows of ``x`` (series of true mean 0) whose error
    covers 0, and the fraction flagged reliable (of the estimates ``found``
    of the rows, default: computed here)."""
    found = found or [errors.mean_error(row, s_taus) for row in x]
    covered = np.mean([abs(row.mean()) <= e["error"] for row, e in zip(x, found)])
    return covered, np.mean([e["reliable"] for e in found])


@pytest.mark.parametrize("phi", [0.5, 0.9])
def test_ar1_errors_cover_the_true_mean(phi):
    x, exact = ar1_batch(TRIALS, 2048, phi, np.random.default_rng(11))
    found = [errors.mean_error(row) for row in x]
    covered, reliable = coverage(x, found=found)
    assert abs(covered - ONE_SIGMA) < BAND, covered
    assert reliable > 0.95
    # tau_int is found: median within 10 % of (1 + phi) / (2 (1 - phi))
    taus = [e["tau_int"] for e in found]
    assert np.median(taus) == pytest.approx(tau_int_of_ar1(phi), rel=0.1)


def test_a_slow_component_is_covered():
    assert tau_int_of_ar1(SLOW) / tau_int_of_ar1(FAST) > 20
    x, exact = two_scales(TRIALS, 4096, FAST, SLOW, SLOW_SHARE, np.random.default_rng(12))
    covered, reliable = coverage(x)
    assert abs(covered - ONE_SIGMA) < BAND, covered
    assert reliable > 0.95


def test_the_standard_window_alone_misses_the_slow_component():
    """Why the longer window is there: Wolff's S = 1.5 alone cuts the slow
    tail off and covers far less than 68 %."""
    x, _ = two_scales(TRIALS, 4096, FAST, SLOW, SLOW_SHARE, np.random.default_rng(12))
    covered, _ = coverage(x, s_taus=(1.5,))
    assert covered < ONE_SIGMA - BAND, covered


def test_on_short_series_the_gamma_method_comes_closer_than_the_engine_s_blocking():
    """100 samples with tau_int 9.5 (a quick-scale run near phi_J): the
    engine's blocking error (timeseries/errors.py, at most 12 blocks of 8)
    covers well under half the time, the Gamma method clearly more (both
    short of 68 %: such runs are flagged, next test)."""
    x, _ = ar1_batch(TRIALS, 100, 0.9, np.random.default_rng(13))
    old = np.mean([abs(row.mean()) <= blocking.mean_error(row)[1] for row in x])
    new, _ = coverage(x)
    assert old < 0.5, old
    assert new > old + 0.08, (new, old)


def test_short_correlated_series_are_flagged_unreliable():
    """100 samples with tau_int 9.5 (the quick scale's runs near phi_J):
    the error is too small and flagged so."""
    x, exact = ar1_batch(TRIALS, 100, 0.9, np.random.default_rng(14))
    covered, reliable = coverage(x)
    assert reliable < 0.05
    assert covered < ONE_SIGMA - BAND


def test_the_error_of_the_error_matches_the_scatter_of_the_errors():
    x, exact = ar1_batch(TRIALS, 2048, 0.9, np.random.default_rng(15))
    found = [errors.mean_error(row) for row in x]
    scatter = np.std([e["error"] for e in found]) / np.mean([e["error"] for e in found])
    stated = np.median([e["relative_error"] for e in found])
    assert 0.5 < scatter / stated < 1.5, (scatter, stated)


def test_independent_samples_and_constant_series():
    rng = np.random.default_rng(16)
    e = errors.mean_error(rng.normal(size=4096))
    assert e["error"] == pytest.approx(1 / 64, rel=0.1) and e["reliable"]
    assert e["tau_int"] == pytest.approx(0.5, abs=0.1)
    flat = errors.mean_error(np.full(100, 3.0))
    assert (flat["value"], flat["error"], flat["reliable"]) == (3.0, 0.0, True)


def test_a_series_whose_autocorrelation_sums_below_zero_gets_a_flagged_error():
    """An alternating short series (rho(1) near -1) makes every window's
    variance sum negative: the error is then that of uncorrelated samples,
    positive (a fit can weigh it), and flagged unreliable. (The smoke
    scale's capped frac_T at phi 0.62 had error 0 this way.)"""
    rng = np.random.default_rng(5)
    x = np.tile([1.0, -1.0], 5) + 0.01 * rng.standard_normal(10)
    result = errors.mean_error(x)
    assert result["error"] == pytest.approx(np.std(x) / np.sqrt(10), rel=1e-12)
    assert result["error"] > 0 and not result["reliable"]


def test_a_ratio_gets_the_propagated_error_and_a_correlated_difference_none():
    rng = np.random.default_rng(17)
    n = 20000
    a = 2.0 + 0.1 * rng.normal(size=n)
    b = 4.0 + 0.1 * rng.normal(size=n)
    e = errors.estimate(lambda p, q: p / q, [a, b])
    expected = 0.5 * math.hypot(0.1 / 2.0, 0.1 / 4.0) / math.sqrt(n)
    assert e["value"] == pytest.approx(a.mean() / b.mean())
    assert e["error"] == pytest.approx(expected, rel=0.1)
    assert errors.estimate(lambda p, q: p - q, [a, a + 1.0])["error"] == pytest.approx(
        0.0, abs=1e-12)


def test_bad_series_are_refused_in_one_line():
    with pytest.raises(errors.ErrorEstimateError, match="at least 4 samples"):
        errors.mean_error(np.zeros(3))
    with pytest.raises(errors.ErrorEstimateError, match="1-d series"):
        errors.gamma_error(np.zeros((10, 2)))
    with pytest.raises(errors.ErrorEstimateError, match="equal length"):
        errors.estimate(lambda p, q: p + q, [np.zeros(10), np.zeros(11)])
    assert math.isnan(errors.mean_error(np.array([1.0, np.nan, 2.0, 3.0]))["error"])


# --------------------------------------------------------------------------
# the spread table on synthetic replicas


def test_ratio_of_a_spread_and_its_error():
    value, error = spread.ratio([1.0, 2.0, 3.0, 4.0, 5.0], [0.5, 1.0, 2.0, 9.0, 1.5])
    assert value == pytest.approx(np.std([1, 2, 3, 4, 5], ddof=1) / 1.5)
    assert error == pytest.approx(value / math.sqrt(8))
    assert math.isnan(spread.ratio([1.0, 2.0], [1.0, 1.0])[0])


def fake_replicas(folder, K, n=2048, phi=0.9, scale=1.0, seed=0):
    """K run files of one scene whose p series are AR(1) of mean 1 (their
    summary value the series mean, the 'engine' error ``scale`` times the
    true one)."""
    x, exact = ar1_batch(K, n, phi, np.random.default_rng(seed))
    paths = []
    for k, row in enumerate(x):
        series = 1.0 + 0.01 * row
        ds = xr.Dataset({"p": ((), series.mean(), {"block_size": 64, "error_reliable": 1}),
                         "p_err": ((), 0.01 * exact * scale),
                         "p_series": (("strain",), series)},
                        coords={"strain": np.arange(n) * 0.01})
        ds.attrs.update(alpha=1.0, phi=0.648, gammadot=1e-3, mu=math.inf, N=256, seed=1 + k,
                        samples=n)
        path = folder / f"run{k}.nc"
        ds.to_netcdf(path, engine="netcdf4")
        paths.append(str(path))
    return paths


def test_the_spread_table_finds_too_small_errors(tmp_path):
    """Engine errors at half their size give a blocking ratio near 2; the
    recomputed errors near 1 (K = 32: the ratio's error 0.13)."""
    paths = fake_replicas(tmp_path, 32, scale=0.5, seed=3)
    rows = spread.spread_table(paths)
    assert list(rows["observable"]) == ["p"] and int(rows["K"][0]) == 32
    assert rows["ratio_blocking"][0] == pytest.approx(2.0, abs=4 * rows["ratio_blocking_err"][0])
    assert rows["ratio_gamma"][0] == pytest.approx(1.0, abs=3 * rows["ratio_gamma_err"][0])
    assert int(rows["reliable"][0]) >= 29
    markdown = spread.spread_markdown(rows)
    assert "| 1 | 0.648 | 0.001 | 256 | p | 32 |" in markdown


def test_the_command_writes_three_tables_and_refuses_lone_runs(tmp_path, capsys):
    paths = fake_replicas(tmp_path, 4, n=256, seed=4)
    out = {ext: tmp_path / f"check.{ext}" for ext in ("csv", "nc", "md")}
    assert analysis_main(["error-check", "--csv", str(out["csv"]), "--nc", str(out["nc"]),
                          "--md", str(out["md"]), *paths]) == 0
    with xr.open_dataset(out["nc"], engine="netcdf4") as ds:
        assert "ratio_gamma" in ds and ds.sizes["row"] == 1
    assert out["md"].read_text().startswith("# Spread of seeds")
    assert analysis_main(["error-check", "--csv", str(out["csv"]), "--nc", str(out["nc"]),
                          "--md", str(out["md"]), *paths[:2]]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: error-check: the scene") and err.count("\n") == 1


# --------------------------------------------------------------------------
# what the aggregation, the fits and the comparison make of the new errors


def test_aggregation_recomputes_the_errors_and_keeps_the_engine_s(tmp_path):
    from analysis.aggregate import aggregate

    paths = fake_replicas(tmp_path, 3, n=2048, scale=0.5, seed=5)
    one = aggregate(paths[:1])
    with xr.open_dataset(paths[0], engine="netcdf4") as ds:
        stored = float(ds["p_err"])
        expected = errors.mean_error(ds["p_series"].values)
    assert float(one["p_err"][0]) == pytest.approx(expected["error"], rel=1e-12)
    assert float(one["p_err_blocking"][0]) == pytest.approx(stored, rel=1e-12)
    assert float(one["p_reliable"][0]) == float(expected["reliable"])
    assert "block_size" not in one["p"].attrs and "error_reliable" not in one["p"].attrs
    # three replicas: their ensemble, unreliable with 2 + own degrees of freedom
    # only where all own errors are reliable and pooled
    three = aggregate(paths)
    assert int(three["replicas"][0]) == 3
    assert np.all(three["p_err_replicas"].values[0] > np.array(
        [float(xr.open_dataset(p)["p_err"]) for p in paths]))   # the gamma errors, not half


def test_an_ensemble_is_reliable_by_its_degrees_of_freedom(tmp_path):
    """Own errors all unreliable (short series): the spread's K - 1 degrees
    of freedom decide, reliable from K = 9 (1/sqrt(2 * 8) = 0.25)."""
    from analysis.aggregate import aggregate

    paths = fake_replicas(tmp_path, 9, n=100, phi=0.95, seed=6)
    assert float(aggregate(paths[:8])["p_reliable"][0]) == 0.0
    assert float(aggregate(paths)["p_reliable"][0]) == 1.0


def ladder(reliable, noise=0.0, seed=0):
    """Four rates of Q = 1 + gammadot^0.5 (errors 0.01, ``noise`` times them
    added), with the flag ``Q_reliable``."""
    g = np.array([1e-4, 1e-3, 1e-2, 1e-1])
    rng = np.random.default_rng(seed)
    q = 1 + g ** 0.5 + noise * 0.01 * rng.normal(size=4)
    return xr.Dataset({"Q": ("gammadot", q), "Q_err": ("gammadot", np.full(4, 0.01)),
                       "Q_reliable": ("gammadot", np.full(4, float(reliable)))},
                      coords={"gammadot": g})


def test_a_fit_on_unreliable_errors_takes_the_birge_factor():
    from analysis.fits import fit_dataset

    trusted = fit_dataset(ladder(True, noise=5.0, seed=1))
    doubted = fit_dataset(ladder(False, noise=5.0, seed=1))
    assert int(trusted["Q_unreliable"]) == 0 and float(trusted["Q_birge"]) == 1.0
    assert int(doubted["Q_unreliable"]) == 4
    chi2, dof = float(doubted["Q_chi2"]), int(doubted["Q_dof"])
    assert chi2 / dof > 1
    assert float(doubted["Q_0_err"]) == pytest.approx(
        float(trusted["Q_0_err"]) * math.sqrt(chi2 / dof), rel=1e-9)


def test_the_comparison_notes_errors_flagged_unreliable():
    from analysis import compare

    items = [compare.Item(1.0, 0.1, 1.02), compare.Item(1.0, 0.1, 1.5, reliable=False),
             compare.Item(1.0, math.nan, 2.0, reliable=False)]
    assert compare.unreliable_note(items) == " [errors of 1 of 3 values flagged unreliable]"
    assert compare.unreliable_note(items[:1]) == ""


def test_the_figures_draw_points_with_unreliable_errors_open():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from figures.common import errorbar

    ds = ladder(True)
    ds["Q_reliable"] = ("gammadot", [1.0, 0.0, 1.0, 0.0])
    fig, ax = plt.subplots()
    errorbar(ax, ds["gammadot"].values, ds, "Q", marker="o", color="C2", label="Q")
    open_ = [line for line in ax.lines if line.get_markerfacecolor() == "white"]
    assert len(open_) == 1
    assert list(open_[0].get_xdata()) == [1e-3, 1e-1]
    assert open_[0].get_label() == "_nolegend_"
    plt.close(fig)
