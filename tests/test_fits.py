"""Tests of analysis.fits: Q = Q0 + a gammadot^b, weighted by statistical errors."""
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from analysis.fits import PowerLawFit, fit_dataset, fit_power_law, power_law

# The study's shear rates: 1e-8 .. 1e-4 in a 1, 2, 5 sequence (13 values).
GAMMADOT = np.append((np.array([1.0, 2.0, 5.0]) * 10.0 ** np.arange(-8, -4)[:, None]).ravel(),
                     1e-4)
TRUE = dict(Q0=1.0, a=50.0, b=0.5)       # a gammadot^b from 0.005 to 0.5


def noisy(rng, rel=0.01, gammadot=GAMMADOT, **params):
    """Synthetic Q with Gaussian noise of relative size rel; returns (Q, err)."""
    true = power_law(gammadot, **(params or TRUE))
    err = rel * np.abs(true)
    return true + err * rng.standard_normal(true.shape), err


def test_exact_data_recovers_parameters():
    true = power_law(GAMMADOT, **TRUE)
    fit = fit_power_law(GAMMADOT, true, 0.01 * true)
    assert isinstance(fit, PowerLawFit)
    assert fit.converged and fit.n == 13 and fit.dof == 10
    assert fit.Q0 == pytest.approx(1.0, rel=1e-8)
    assert fit.a == pytest.approx(50.0, rel=1e-6)
    assert fit.b == pytest.approx(0.5, rel=1e-8)
    assert fit.chi2 < 1e-12
    np.testing.assert_allclose(fit.evaluate(GAMMADOT), true, rtol=1e-9)


def test_noisy_fit_close_and_fitted_curve_error():
    rng = np.random.default_rng(7)
    Q, err = noisy(rng)
    fit = fit_power_law(GAMMADOT, Q, err)
    assert fit.converged
    assert abs(fit.Q0 - 1.0) < 4 * fit.Q0_err
    assert abs(fit.b - 0.5) < 4 * fit.b_err
    # The band at the smallest shear rate is about the Q0 error (a g^b is small there).
    band = fit.evaluate_err(GAMMADOT)
    assert band.shape == GAMMADOT.shape and np.all(band > 0)
    assert band[0] == pytest.approx(fit.Q0_err, rel=0.5)
    assert fit.cov.shape == (3, 3) and not fit.cov.flags.writeable
    np.testing.assert_allclose(np.sqrt(np.diag(fit.cov)), [fit.Q0_err, fit.a_err, fit.b_err])


def test_coverage_of_stated_errors():
    """Over 200 noisy data sets the 1-sigma intervals cover the truth ~68% of the time."""
    rng = np.random.default_rng(2026)
    n = 200
    hits = {"Q0": 0, "a": 0, "b": 0}
    chi2 = []
    for _ in range(n):
        Q, err = noisy(rng)
        fit = fit_power_law(GAMMADOT, Q, err)
        assert fit.converged
        for key in hits:
            hits[key] += abs(getattr(fit, key) - TRUE[key]) < getattr(fit, f"{key}_err")
        chi2.append(fit.chi2)
    tol = 3 * np.sqrt(0.683 * 0.317 / n)       # three binomial standard deviations
    for key, count in hits.items():
        assert abs(count / n - 0.683) < tol, (key, count / n)
    # chi2 has mean dof = 10 for correct errors (sd of the mean of 200: 0.32).
    assert abs(np.mean(chi2) - 10) < 1.5


def test_other_shapes_few_points_and_scale():
    rng = np.random.default_rng(3)
    g = np.array([1e-7, 1e-6, 1e-5, 1e-4, 2e-4])
    # Decreasing towards Q0, b > 1, tiny values: scaling must not matter.
    params = dict(Q0=-3e-6, a=-2e-3, b=1.3)
    Q, err = noisy(rng, rel=1e-3, gammadot=g, **params)
    err = np.maximum(err, 1e-9)
    fit = fit_power_law(g, Q, err)
    assert fit.converged and fit.n == 5
    assert abs(fit.Q0 - params["Q0"]) < 4 * fit.Q0_err
    assert abs(fit.b - params["b"]) < 4 * fit.b_err


@pytest.mark.parametrize("seed", [None, 0, 1])
def test_constant_data_is_flagged_not_crashing(seed):
    # No gammadot dependence: b is undetermined. The fit must say so, either
    # by converged = False (b on a bound) or by an error of b larger than b.
    g = GAMMADOT
    noise = np.zeros(g.size) if seed is None else 0.01 * np.random.default_rng(seed).standard_normal(g.size)
    fit = fit_power_law(g, 2.0 + noise, np.full(g.size, 0.01))
    assert (not fit.converged) or not (fit.b_err < fit.b)
    assert fit.Q0 == pytest.approx(2.0, abs=0.01)


@pytest.mark.parametrize("g, Q, err, message", [
    ([1e-6, 1e-5, 1e-4], [1, 2, 3], [0.1, 0.1, 0.1], "at least 4 points"),
    ([1e-7, 1e-6, 1e-5, 1e-4], [1, np.nan, 2, 3], [0.1] * 4, "Q contains non-finite"),
    ([1e-7, 1e-6, 1e-5, 1e-4], [1, 2, 2, 3], [0.1, np.inf, 0.1, 0.1], "Q_err contains non-finite"),
    ([1e-7, 1e-6, 1e-5, 1e-4], [1, 2, 2, 3], [0.1, 0.0, 0.1, 0.1], "Q_err must be positive"),
    ([1e-7, 1e-6, 1e-5, 1e-4], [1, 2, 2, 3], [0.1, -0.1, 0.1, 0.1], "Q_err must be positive"),
    ([0.0, 1e-6, 1e-5, 1e-4], [1, 2, 2, 3], [0.1] * 4, "gammadot must be positive"),
    ([-1e-7, 1e-6, 1e-5, 1e-4], [1, 2, 2, 3], [0.1] * 4, "gammadot must be positive"),
    ([1e-6, 1e-6, 1e-5, 1e-4], [1, 2, 2, 3], [0.1] * 4, "distinct shear rates"),
    ([1e-7, 1e-6, 1e-5, 1e-4], [1, 2, 3], [0.1] * 4, "equal length"),
])
def test_bad_input_raises_clear_error(g, Q, err, message):
    with pytest.raises(ValueError, match=message):
        fit_power_law(g, Q, err)


def test_bad_bounds():
    with pytest.raises(ValueError, match="b_bounds"):
        fit_power_law(GAMMADOT, power_law(GAMMADOT, **TRUE), np.full(13, 0.01), b_bounds=(0, 1))


def synthetic_dataset(rng):
    """Dataset over (alpha, phi, gammadot) with vw = Q0(alpha, phi) + a g^b and errors."""
    alpha = np.array([1.0, 1.02])
    phi = np.array([0.646, 0.648, 0.650])
    Q0 = 0.2 + alpha[:, None] - 1 + 10 * (phi[None, :] - 0.64)     # known limits
    true = Q0[..., None] + 20.0 * GAMMADOT[None, None, :] ** 0.4
    err = 0.005 * true
    vw = true + err * rng.standard_normal(true.shape)
    vw[1, 2, 3] = np.nan                       # one missing run
    W = np.full_like(vw, np.nan)               # undefined for every point: not fitted
    coords = {"alpha": alpha, "phi": phi, "gammadot": GAMMADOT}
    dims = ("alpha", "phi", "gammadot")
    ds = xr.Dataset({
        "vw": (dims, vw, {"units": "1", "long_name": "v/w"}),
        "vw_err": (dims, err, {"units": "1"}),
        "W": (dims, W, {"units": "1", "long_name": "W"}),
        "W_err": (dims, W, {"units": "1"}),
        "p": (dims, true, {"units": "k_e/d_s^3"}),      # no p_err: skipped
    }, coords=coords)
    return ds, Q0


def test_fit_dataset_values_attrs_and_netcdf(tmp_path):
    rng = np.random.default_rng(11)
    ds, Q0 = synthetic_dataset(rng)
    out = fit_dataset(ds)
    assert "p_0" not in out
    for name in ("vw_0", "vw_0_err", "vw_a", "vw_a_err", "vw_b", "vw_b_err", "vw_cov",
                 "vw_chi2", "vw_dof", "vw_n", "vw_converged", "W_0"):
        assert name in out, name
        assert "units" in out[name].attrs and "long_name" in out[name].attrs
    assert out["vw_0"].dims == ("alpha", "phi")
    assert out["vw_cov"].dims == ("alpha", "phi", "fit_param", "fit_param2")
    assert bool(out["vw_converged"].all())
    pull = (out["vw_0"] - Q0) / out["vw_0_err"]
    assert float(np.abs(pull).max()) < 4
    assert int(out["vw_n"].sel(alpha=1.02, phi=0.650)) == 12       # missing run dropped
    assert int(out["vw_n"].sel(alpha=1.0, phi=0.646)) == 13
    assert np.all(np.isnan(out["W_0"])) and not bool(out["W_converged"].any())
    assert "t0^b" in out["vw_a"].attrs["units"]
    path = tmp_path / "extrapolations.nc"
    out.to_netcdf(path)
    back = xr.load_dataset(path)
    xr.testing.assert_allclose(back["vw_0"], out["vw_0"])
    assert back["vw_converged"].dtype == bool


def test_fit_dataset_errors():
    rng = np.random.default_rng(1)
    ds, _ = synthetic_dataset(rng)
    with pytest.raises(ValueError, match="no dimension 'shear'"):
        fit_dataset(ds, dim="shear")
    with pytest.raises(ValueError, match="p_err is missing"):
        fit_dataset(ds, variables=["p"])
    bad = ds.copy(deep=True)
    bad["vw_err"][0, 1, 4] = 0.0
    with pytest.raises(ValueError, match=r"fit of vw at \{'alpha': 1.0, 'phi': 0.648\}"):
        fit_dataset(bad)


def test_analysis_does_not_import_numba_or_engine():
    code = ("import sys, analysis.fits, analysis.jamming; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('numba', 'engine')]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)
