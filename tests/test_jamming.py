"""Tests of analysis.jamming: phi_J from p(phi, gammadot), on synthetic scaling data.

Synthetic pressure (critical scaling, smooth, documented here once):

    p(phi, gammadot) = gammadot^q * g(x),    x = (phi - phi_J) / (x0 * gammadot^s),

    ln g(x) = int_0^x m(t) / sqrt(1 + t^2) dt,
    m(t)    = (y + beta)/2 + (y - beta)/2 * tanh(2 t),   y = q/s,  beta = (2 - q)/s.

At phi_J (x = 0) p is the pure power law gammadot^q. For x -> +inf,
g ~ x^y and p -> x0^-y (phi - phi_J)^y: a yield pressure. For x -> -inf,
g ~ |x|^-beta and p ~ gammadot^2 / |phi - phi_J|^beta: the bend-down towards
gammadot^2. g is analytic at x = 0 (ln g ~ 2 x/s near 0, so the curvature
changes sign linearly in phi - phi_J) and the local exponent
q - s x (ln g)'(x) is monotonic in x between 2 and 0. The width of the
critical region at shear rate gammadot is x0 * gammadot^s: with s = 0.3,
x0 = 2 it is 0.008 at 1e-8 and 0.032 at 1e-6.
"""
import numpy as np
import pytest
import xarray as xr
from scipy.integrate import cumulative_trapezoid

from analysis.jamming import (exponent_at, jamming_dataset, local_exponents,
                              phi_J_from_curvature, phi_J_from_exponent)

GAMMADOT = np.append((np.array([1.0, 2.0, 5.0]) * 10.0 ** np.arange(-8, -4)[:, None]).ravel(),
                     1e-4)
Q, S, X0 = 0.4, 0.3, 2.0


def _ln_g(q, s):
    y, beta = q / s, (2 - q) / s
    t = np.sinh(np.linspace(-12, 12, 24001))       # dense in asinh(t), wide in t
    m = (y + beta) / 2 + (y - beta) / 2 * np.tanh(2 * t)
    ln_g = cumulative_trapezoid(m / np.sqrt(1 + t * t), t, initial=0.0)
    return t, ln_g - np.interp(0.0, t, ln_g)


_T, _LN_G = _ln_g(Q, S)


def scaling_pressure(phi, gammadot, phi_J, x0=X0):
    """The synthetic p of the module docstring, shape (len(phi), len(gammadot))."""
    g = np.asarray(gammadot, dtype=np.float64)[None, :]
    x = (np.asarray(phi, dtype=np.float64)[:, None] - phi_J) / (x0 * g**S)
    return g**Q * np.exp(np.interp(x, _T, _LN_G))


def noisy(p, rng, rel=0.02):
    err = rel * p
    return p + err * rng.standard_normal(p.shape), err


def grid(rng, spacing, lo=0.620, hi=0.680):
    """A phi grid of the given spacing at a random offset (phi_J not on a grid point)."""
    return np.arange(lo, hi, spacing) + spacing * rng.uniform()


def test_synthetic_form_has_the_three_regimes():
    phi = np.array([0.60, 0.648, 0.70])
    p = scaling_pressure(phi, GAMMADOT, 0.648)
    slope = np.diff(np.log(p), axis=1) / np.diff(np.log(GAMMADOT))
    np.testing.assert_allclose(slope[1], Q, rtol=1e-6)          # pure power law
    assert slope[0, 0] > 1.9 and np.all(np.diff(slope[0]) < 0)   # -> gammadot^2
    assert slope[2, 0] < 0.05 and np.all(np.diff(slope[2]) > 0)  # -> yield value
    assert np.all(slope > 0)                                      # p grows with gammadot


def test_curvature_negative_below_positive_above():
    phi = np.array([0.630, 0.640, 0.646, 0.648, 0.650, 0.656, 0.670])
    p = scaling_pressure(phi, GAMMADOT, 0.648)
    loc = local_exponents(phi, GAMMADOT, p, 0.01 * p)
    c = loc.curvature
    assert np.all(c[phi < 0.648] < 0) and np.all(c[phi > 0.648] > 0)
    assert abs(c[3]) < 1e-9                                      # zero at phi_J exactly
    assert loc.q[3] == pytest.approx(Q, abs=1e-9)
    assert np.all(np.diff(loc.q) < 0)                            # exponent falls with phi


@pytest.mark.parametrize("spacing", [0.002, 0.004, 0.005])
def test_curvature_recovers_phi_J(spacing):
    """Within 0.002 with 1% errors of p; within the stated error as often as it claims with 2%."""
    rng = np.random.default_rng(int(spacing * 1e4))
    phi_J, n = 0.648, 60
    for _ in range(n):
        phi = grid(rng, spacing)
        p, err = noisy(scaling_pressure(phi, GAMMADOT, phi_J), rng, rel=0.01)
        est = phi_J_from_curvature(phi, GAMMADOT, p, err)
        assert est.method == "curvature"
        assert abs(est.phi_J - phi_J) < 0.002
        assert abs(est.q - Q) < 3 * est.q_err
    one = two = 0
    for _ in range(n):
        phi = grid(rng, spacing)
        p, err = noisy(scaling_pressure(phi, GAMMADOT, phi_J), rng, rel=0.02)
        est = phi_J_from_curvature(phi, GAMMADOT, p, err)
        assert est.phi_J_err == pytest.approx(np.hypot(est.phi_J_err_stat, est.phi_J_err_sys))
        assert abs(est.phi_J - phi_J) < 0.003
        one += abs(est.phi_J - phi_J) < est.phi_J_err
        two += abs(est.phi_J - phi_J) < 2 * est.phi_J_err
    # The interpolation bias (a fraction of the spacing) is part of the stated
    # error (module docstring); 1 sigma should cover about 68%, 2 sigma ~95%.
    assert 0.5 < one / n < 0.9 and two / n >= 0.88, (one / n, two / n)


def test_stat_error_coverage_with_exactly_linear_curvature():
    """ln p = ln C + q L + k (phi - phi_J) (L - Lc)^2 / 2: c(phi) = k (phi - phi_J) exactly.

    With no nonlinearity, the statistical error alone must cover the truth
    about 68% of the time (200 data sets, 3 binomial standard deviations).
    """
    rng = np.random.default_rng(5)
    L = np.log(GAMMADOT)
    Lc = L[:7].mean()
    n, hits, hits_total = 200, 0, 0
    for _ in range(n):
        phi_J = 0.648 + 0.004 * rng.uniform(-1, 1)
        phi = np.arange(0.630, 0.670, 0.004)
        lnp = 0.5 + Q * L[None, :] + 20.0 * (phi[:, None] - phi_J) * (L[None, :] - Lc) ** 2 / 2
        p, err = noisy(np.exp(lnp), rng, rel=0.01)
        est = phi_J_from_curvature(phi, GAMMADOT, p, err)
        hits += abs(est.phi_J - phi_J) < est.phi_J_err_stat
        hits_total += abs(est.phi_J - phi_J) < est.phi_J_err
    tol = 3 * np.sqrt(0.683 * 0.317 / n)
    assert abs(hits / n - 0.683) < tol, hits / n
    assert hits_total >= hits                    # the total error is never smaller


def test_equal_exponent_linear_q_coverage():
    """p = C gammadot^q(phi), q(phi) = 0.8 - 40 (phi - 0.65): q(phi) = q_ref at a known phi."""
    rng = np.random.default_rng(8)
    phi = np.arange(0.630, 0.670, 0.004)
    n, hits = 200, 0
    for _ in range(n):
        q_ref = 0.4 + 0.1 * rng.uniform(-1, 1)
        phi_true = 0.65 + (0.8 - q_ref) / 40 - 0.01
        q_phi = 0.8 - 40 * (phi - 0.64)
        p, err = noisy(2.0 * GAMMADOT[None, :] ** q_phi[:, None], rng, rel=0.01)
        est = phi_J_from_exponent(phi, GAMMADOT, p, err, q_ref)
        assert est.method == "exponent" and est.q == q_ref
        hits += abs(est.phi_J - phi_true) < est.phi_J_err_stat
    tol = 3 * np.sqrt(0.683 * 0.317 / n)
    assert abs(hits / n - 0.683) < tol, hits / n


def test_equal_exponent_recovers_phi_J_of_other_alpha():
    # Same scaling form, same q, phi_J = 0.660: where q(phi) = q_ref is phi_J.
    rng = np.random.default_rng(9)
    for _ in range(20):
        phi = grid(rng, 0.004)
        p, err = noisy(scaling_pressure(phi, GAMMADOT, 0.660), rng)
        est = phi_J_from_exponent(phi, GAMMADOT, p, err, q_ref=Q, q_ref_err=0.01)
        assert abs(est.phi_J - 0.660) < 0.002
        assert abs(est.phi_J - 0.660) < 3 * est.phi_J_err
    # q_ref_err enters the error: with a larger one the error grows.
    small = phi_J_from_exponent(phi, GAMMADOT, p, err, q_ref=Q, q_ref_err=0.0)
    large = phi_J_from_exponent(phi, GAMMADOT, p, err, q_ref=Q, q_ref_err=0.1)
    assert large.phi_J == small.phi_J and large.phi_J_err > small.phi_J_err


def test_exponent_at():
    phi = np.arange(0.630, 0.670, 0.002)
    p = scaling_pressure(phi, GAMMADOT, 0.648)
    q, q_err = exponent_at(0.648, phi, GAMMADOT, p, 0.01 * p)
    assert q == pytest.approx(Q, abs=0.02) and q_err > 0
    q2, q2_err = exponent_at(0.648, phi, GAMMADOT, p, 0.01 * p, phi_target_err=0.001)
    assert q2 == q and q2_err > q_err
    with pytest.raises(ValueError, match="outside the densities"):
        exponent_at(0.70, phi, GAMMADOT, p, 0.01 * p)


def test_missing_runs_are_left_out():
    rng = np.random.default_rng(12)
    phi = grid(rng, 0.004)
    p, err = noisy(scaling_pressure(phi, GAMMADOT, 0.648), rng)
    p[3, 0] = np.nan            # one missing run
    p[5, :10] = np.nan          # a density with only 3 shear rates: dropped
    loc = local_exponents(phi, GAMMADOT, p, err)
    assert loc.phi.size == phi.size - 1 and phi[5] not in loc.phi
    assert loc.n_rates[3] == 7
    est = phi_J_from_curvature(phi, GAMMADOT, p, err)
    assert abs(est.phi_J - 0.648) < 0.002


@pytest.mark.parametrize("phi, p_scale, message", [
    (np.arange(0.60, 0.64, 0.005), 1.0, "all values are negative"),     # all below phi_J
    (np.arange(0.66, 0.70, 0.005), 1.0, "all values are positive"),     # all above
    (np.arange(0.60, 0.70, 0.01), -1.0, "p must be positive"),
])
def test_bad_data_raise(phi, p_scale, message):
    p = p_scale * scaling_pressure(phi, GAMMADOT, 0.648)
    with pytest.raises(ValueError, match=message):
        phi_J_from_curvature(phi, GAMMADOT, p, np.abs(0.01 * p))


def test_bad_inputs_raise():
    phi = np.arange(0.63, 0.67, 0.004)
    p = scaling_pressure(phi, GAMMADOT, 0.648)
    with pytest.raises(ValueError, match="shape"):
        phi_J_from_curvature(phi, GAMMADOT, p[:, :-1], 0.01 * p)
    with pytest.raises(ValueError, match="strictly increasing"):
        phi_J_from_curvature(phi[::-1], GAMMADOT, p, 0.01 * p)
    with pytest.raises(ValueError, match="p_err must be positive"):
        phi_J_from_curvature(phi, GAMMADOT, p, 0 * p)
    with pytest.raises(ValueError, match="gammadot must be finite and positive"):
        phi_J_from_curvature(phi, -GAMMADOT, p, 0.01 * p)
    with pytest.raises(ValueError, match="fewer than 2 densities"):
        phi_J_from_curvature(phi, GAMMADOT[:3], p[:, :3], 0.01 * p[:, :3])
    with pytest.raises(ValueError, match="n_lowest"):
        local_exponents(phi, GAMMADOT, p, 0.01 * p, n_lowest=3)
    with pytest.raises(ValueError, match="q_ref = 2.5"):
        phi_J_from_exponent(phi, GAMMADOT, p, 0.01 * p, q_ref=2.5)


def pressure_dataset(rng, phi_J=None):
    """p(alpha, phi, gammadot) with errors, one phi_J per alpha, a common phi grid."""
    phi_J = phi_J or {1.0: 0.648, 1.02: 0.652, 1.5: 0.660}
    alpha = np.array(sorted(phi_J))
    phi = np.round(np.arange(0.630, 0.680, 0.004), 3)
    p = np.stack([scaling_pressure(phi, GAMMADOT, phi_J[a]) for a in alpha])
    p, err = noisy(p, rng)
    p[2, 0, :] = np.nan                        # a density not run at alpha = 1.5
    dims = ("alpha", "phi", "gammadot")
    return xr.Dataset({"p": (dims, p, {"units": "k_e/d_s^3"}), "p_err": (dims, err)},
                      coords={"alpha": alpha, "phi": phi, "gammadot": GAMMADOT}), phi_J


def test_jamming_dataset_determined_and_netcdf(tmp_path):
    ds, truth = pressure_dataset(np.random.default_rng(21))
    out = jamming_dataset(ds, reference_alpha=1.0, curvature_alphas=(1.0, 1.02))
    assert list(out["method"].values) == ["curvature", "curvature", "exponent"]
    assert not bool(out["configured"].any())
    for a, value in truth.items():
        row = out.sel(alpha=a)
        assert abs(float(row["phi_J"]) - value) < 0.002, a
        assert float(row["phi_J_err"]) > 0
    assert out.attrs["q_ref"] == pytest.approx(Q, abs=0.03)
    assert float(out["q"].sel(alpha=1.5)) == out.attrs["q_ref"]
    for name in out.data_vars:
        assert "long_name" in out[name].attrs and "units" in out[name].attrs
    path = tmp_path / "phi_J.nc"
    out.to_netcdf(path)
    back = xr.load_dataset(path)
    assert list(back["method"].values) == list(out["method"].values)
    assert back["configured"].dtype == bool
    xr.testing.assert_allclose(back["phi_J"], out["phi_J"])


def test_jamming_dataset_configured_override():
    ds, _ = pressure_dataset(np.random.default_rng(22))
    ds = ds.isel(phi=slice(None, None, -1))    # the order of phi does not matter
    out = jamming_dataset(ds, configured={1.0: 0.648, 1.02: (0.652, 0.001)})
    assert list(out["configured"].values) == [True, True, False]
    assert list(out["method"].values) == ["configured", "configured", "exponent"]
    assert float(out["phi_J"].sel(alpha=1.0)) == 0.648
    assert np.isnan(float(out["phi_J_err"].sel(alpha=1.0)))
    assert float(out["phi_J_err"].sel(alpha=1.02)) == 0.001
    # q at a configured phi_J is still measured; it is the reference q_ref.
    assert float(out["q"].sel(alpha=1.0)) == pytest.approx(Q, abs=0.03)
    assert abs(float(out["phi_J"].sel(alpha=1.5)) - 0.660) < 0.002


def test_jamming_dataset_errors():
    ds, _ = pressure_dataset(np.random.default_rng(23))
    with pytest.raises(ValueError, match="reference alpha = 2"):
        jamming_dataset(ds, reference_alpha=2.0)
    with pytest.raises(ValueError, match="no variable 'sigma'"):
        jamming_dataset(ds, variable="sigma")
    low = ds.sel(phi=ds.phi < 0.651)           # alpha 1.02, 1.5 never jam here
    with pytest.raises(ValueError, match="phi_J at alpha = 1.02: .*configure it"):
        jamming_dataset(low, curvature_alphas=(1.0, 1.02))
