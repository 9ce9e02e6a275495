"""Jamming density phi_J(alpha) from the pressure p(phi, gammadot) (docs/model.md, section 6.2).

At ``phi_J`` the pressure is a pure power law at small shear rates,
``p ~ gammadot**q``. Below ``phi_J`` it bends down towards ``gammadot**2``,
above it levels off at a yield value. In ``L = ln gammadot`` the local
exponent ``q_loc = d ln p / dL`` therefore

- below ``phi_J`` *increases* towards 2 as ``gammadot -> 0``, i.e. decreases
  with ``L``: the curvature ``c = d^2 ln p / dL^2`` is **negative**;
- at ``phi_J`` is constant, ``c = 0``;
- above ``phi_J`` *decreases* towards 0 as ``gammadot -> 0``, i.e. increases
  with ``L``: ``c`` is **positive**.

(For the critical-scaling form ``p = gammadot^q g(dphi / gammadot^s)`` one
has ``c = s^2 h''(ln x)`` with ``h(u) = ln g(e^u)``, negative for ``x < 0``
and positive for ``x > 0``.)

**Local fits** (:func:`local_exponents`). At each ``phi`` the lowest
``n_lowest`` shear rates are used, with ``y = ln p`` and its error
``s_y = p_err / p``:

- curvature: weighted quadratic ``y = c0 + c1 (L - Lm) + (c/2) (L - Lm)^2``
  (``Lm`` the weighted mean of ``L``), ``c`` with its error from the
  covariance ``(X^T W X)^-1`` (absolute errors, not rescaled);
- exponent: weighted straight line ``y = e0 + q (L - Lm)``, i.e. the pure
  power law ``p = C gammadot^q`` fitted over the same shear rates.

**Curvature criterion** (:func:`phi_J_from_curvature`). ``phi_J`` is where
``c(phi)`` crosses zero from below. The crossing is located robustly: the
split of the ordered ``phi`` into "below" and "above" that disagrees least
with the signs of ``c`` (each disagreement weighted by ``|c| / s_c``) is
taken, and a weighted polynomial ``P(phi)`` of degree ``degree`` (default
1) is fitted to the ``window`` densities (default 1) on each side of it; by
default this is linear interpolation between the two bracketing densities.
With ``P(phi; k) = sum_j k_j (phi - phi_m)^j`` and its root ``phi_J``,

    var_stat(phi_J) = (g^T C_k g) * B,   g_j = -(phi_J - phi_m)^j / P'(phi_J),

``C_k`` the covariance of ``k`` and ``B = max(1, chi2/dof)`` the Birge factor
(where the fit has dof > 0: if it does not describe ``c(phi)`` within errors,
the error is inflated). ``c(phi)`` is not linear over a grid spacing when
the spacing is comparable to the width of the critical region at the lowest
shear rate, and it is asymmetric (steeper below ``phi_J``), so the
interpolation has a systematic error (in the synthetic tests ``phi_J``
comes out too high, on average by up to about a third of the spacing). It
is estimated from the two wider stencils in which the innermost density on
one side is replaced by the next one outwards (pairs ``(k-2, k)`` and
``(k-1, k+1)`` instead of ``(k-1, k)``): ``sys = mean |phi_J(wide) -
phi_J| / 2``, and ``phi_J_err = hypot(stat, sys)``. On synthetic scaling data
(1-2% errors, spacings 0.002-0.005) with a critical region at the lowest
shear rate at least about as wide as the spacing, the stated error covers
the truth in about 70-76% of the cases at one sigma and 95-99% at two; with
a narrower critical region the coverage falls (to about 45% / 75%): the
densities then do not resolve the crossover, and a finer grid near
``phi_J`` is the remedy. The exponent ``q`` at ``phi_J`` is the weighted line
``q(phi)`` through the same densities, evaluated at ``phi_J``, its error
including ``|dq/dphi| phi_J_err``.

**Equal-exponent criterion** (:func:`phi_J_from_exponent`). For an aspect
ratio other than the reference, ``phi_J(alpha)`` is the density where the
fitted small-shear-rate exponent equals the reference one, ``q(phi) =
q_ref``; ``q(phi)`` decreases with ``phi``, and the crossing of ``q(phi) -
q_ref`` is found as above, with ``q_ref_err / |dq/dphi|`` added in
quadrature to the error.

Points where ``p`` or ``p_err`` is not finite (missing runs) are left out;
a ``phi`` with fewer than 4 shear rates left is left out of the crossing.

Tests: ``tests/test_jamming.py`` (synthetic critical-scaling data with
noise: sign of the curvature, recovery of ``phi_J`` within its error and
within 0.002, the equal-exponent criterion, configured values, the Dataset
and its netCDF round trip).
"""
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .lsq import weighted_polyfit

#: Fewest shear rates a local quadratic fit is allowed on (dof >= 1).
MIN_RATES = 4

#: Default number of lowest shear rates used at each phi.
N_LOWEST = 7

#: Default number of phi values on each side of a crossing used to interpolate it.
WINDOW = 1

#: Default degree of the polynomial interpolating a crossing (1: linear).
DEGREE = 1


@dataclass(frozen=True)
class LocalExponents:
    """Per-phi small-shear-rate fits of ``ln p`` against ``ln gammadot``.

    Arrays over the ``phi`` that had enough shear rates: ``q`` the exponent of
    a pure power law, ``curvature`` the second derivative ``d^2 ln p /
    d (ln gammadot)^2`` of a quadratic, each with its one-sigma error;
    ``n_rates`` the number of shear rates used.
    """

    phi: np.ndarray
    q: np.ndarray
    q_err: np.ndarray
    curvature: np.ndarray
    curvature_err: np.ndarray
    n_rates: np.ndarray


def _validate(phi, gammadot, p, p_err):
    phi = np.asarray(phi, dtype=np.float64)
    g = np.asarray(gammadot, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64)
    s = np.asarray(p_err, dtype=np.float64)
    if phi.ndim != 1 or g.ndim != 1:
        raise ValueError("phi and gammadot must be 1-d arrays")
    if p.shape != (phi.size, g.size) or s.shape != p.shape:
        raise ValueError(
            f"p and p_err must have shape (len(phi), len(gammadot)) = "
            f"{(phi.size, g.size)}, got {p.shape} and {s.shape}")
    if not np.all(np.isfinite(phi)) or np.any(np.diff(phi) <= 0):
        raise ValueError("phi must be finite and strictly increasing")
    if not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise ValueError("gammadot must be finite and positive")
    ok = np.isfinite(p) & np.isfinite(s)
    if np.any(p[ok] <= 0):
        raise ValueError("pressure p must be positive")
    if np.any(s[ok] <= 0):
        raise ValueError("p_err must be positive (statistical errors of p)")
    return phi, g, p, s


def local_exponents(phi, gammadot, p, p_err, n_lowest=N_LOWEST):
    """Exponent and curvature of ``ln p`` vs ``ln gammadot`` at each phi.

    ``p[i, k]`` is the pressure at ``phi[i]``, ``gammadot[k]``; ``p_err`` its
    error. At each phi the ``n_lowest`` lowest shear rates with finite data
    are used (at least 4). See the module docstring.
    """
    phi, g, p, s = _validate(phi, gammadot, p, p_err)
    if n_lowest < MIN_RATES:
        raise ValueError(f"n_lowest must be at least {MIN_RATES}, got {n_lowest}")
    order = np.argsort(g)
    rows = []
    for i in range(phi.size):
        keep = [k for k in order if np.isfinite(p[i, k]) and np.isfinite(s[i, k])]
        keep = np.asarray(keep[:n_lowest], dtype=np.int64)
        if keep.size < MIN_RATES:
            continue  # too few shear rates at this density: left out
        L = np.log(g[keep])
        y = np.log(p[i, keep])
        sy = s[i, keep] / p[i, keep]
        w = 1.0 / sy**2
        Lc = L - np.sum(w * L) / np.sum(w)   # centred: slope and level uncorrelated
        lin, lin_cov, _ = weighted_polyfit(Lc, y, sy, 1)
        quad, quad_cov, _ = weighted_polyfit(Lc, y, sy, 2)
        rows.append((phi[i], lin[1], np.sqrt(lin_cov[1, 1]),
                     2.0 * quad[2], 2.0 * np.sqrt(quad_cov[2, 2]), keep.size))
    if len(rows) < 2:
        raise ValueError(
            f"fewer than 2 densities have at least {MIN_RATES} shear rates with data")
    cols = [np.asarray(c) for c in zip(*rows)]
    return LocalExponents(phi=cols[0], q=cols[1], q_err=cols[2], curvature=cols[3],
                          curvature_err=cols[4], n_rates=cols[5].astype(np.int64))


def _best_split(y, y_err, rising):
    """Index ``k`` so that ``y[:k]`` is "below" and ``y[k:]`` "above" the crossing.

    For ``rising`` the expected signs are negative then positive (else the
    reverse); the split minimising the significance-weighted count of points
    with the wrong sign is returned (the earliest on a tie), ``1 <= k <= n-1``.
    """
    z = y / y_err if rising else -y / y_err
    n = z.size
    cost = [np.sum(np.clip(z[:k], 0, None)) + np.sum(np.clip(-z[k:], 0, None))
            for k in range(1, n)]
    return 1 + int(np.argmin(cost))


def _fit_root(x, y, y_err, idx, rising, degree, near):
    """Root of a weighted polynomial through ``(x, y)[idx]``, nearest to ``near``.

    Only roots where the polynomial has the expected slope sign count.
    Returns ``(x0, x0_err, slope)``. With ``P(x; k) = sum_j k_j (x - xm)^j``,
    ``dx0/dk_j = -(x0 - xm)^j / P'(x0)`` gives the delta-method error,
    inflated by the Birge factor ``sqrt(max(1, chi2/dof))`` where dof > 0.
    """
    deg = min(degree, idx.size - 1)
    xm = x[idx].mean()
    coef, cov, chi2 = weighted_polyfit(x[idx] - xm, y[idx], y_err[idx], deg)
    poly = np.polynomial.Polynomial(coef)
    dpoly = poly.deriv()
    roots = poly.roots()
    roots = roots[np.abs(roots.imag) < 1e-12].real
    roots = roots[(dpoly(roots) > 0) if rising else (dpoly(roots) < 0)]
    if roots.size == 0:
        raise ValueError("no zero crossing: the local fit has no root of the expected slope")
    r = roots[np.argmin(np.abs(roots - (near - xm)))]
    slope = float(dpoly(r))
    grad = -(r ** np.arange(deg + 1)) / slope
    dof = idx.size - deg - 1
    birge = max(1.0, chi2 / dof) if dof > 0 else 1.0
    return float(xm + r), float(np.sqrt(grad @ cov @ grad * birge)), slope


def _crossing(x, y, y_err, rising, window, degree):
    """Zero of ``y(x)`` near its sign change, with statistical and interpolation errors.

    The polynomial of ``degree`` is fitted to the ``window`` points on each
    side of the split ``k`` found by :func:`_best_split` (the stencil). The
    interpolation error is estimated from two wider stencils, each with its
    innermost point on one side replaced by the next point outwards (for
    the default linear interpolation: the pairs ``(k-2, k)`` and ``(k-1,
    k+1)`` instead of ``(k-1, k)``): ``sys = mean |x0_wide - x0| / 2``. If
    ``y`` is linear the wide stencils agree with the narrow one up to noise.
    Returns ``(x0, stat, sys, slope, used)``.
    """
    if np.all(y < 0) or np.all(y > 0):
        sign = "negative" if np.all(y < 0) else "positive"
        raise ValueError(f"no zero crossing: all values are {sign}")
    k = _best_split(y, y_err, rising)
    below = np.arange(max(0, k - window), k)
    above = np.arange(k, min(y.size, k + window))
    used = np.concatenate([below, above])
    near = 0.5 * (x[k - 1] + x[k])
    x0, stat, slope = _fit_root(x, y, y_err, used, rising, degree, near)
    shifts = []
    wide = []
    if below[0] - 1 >= 0:
        wide.append(np.concatenate([below[:-1], [below[0] - 1], above]))
    if above[-1] + 1 < y.size:
        wide.append(np.concatenate([below, above[1:], [above[-1] + 1]]))
    for idx in wide:
        try:
            shifts.append(abs(_fit_root(x, y, y_err, np.sort(idx), rising, degree, near)[0] - x0))
        except ValueError:
            pass    # a wide stencil without a usable root says nothing
    sys = 0.5 * float(np.mean(shifts)) if shifts else 0.0
    return x0, stat, sys, slope, used


def _line_value(x, y, y_err, used, x0):
    """Value and error at ``x0`` of the weighted line through ``(x, y)[used]``.

    Returns ``(value, error, slope)``; the error is Birge-inflated as above.
    """
    xm = x[used].mean()
    coef, cov, chi2 = weighted_polyfit(x[used] - xm, y[used], y_err[used], 1)
    grad = np.array([1.0, x0 - xm])
    dof = used.size - 2
    birge = max(1.0, chi2 / dof) if dof > 0 else 1.0
    return (float(coef[0] + coef[1] * (x0 - xm)),
            float(np.sqrt(grad @ cov @ grad * birge)), float(coef[1]))


@dataclass(frozen=True)
class JammingEstimate:
    """``phi_J`` with its error and the exponent ``q`` of ``p ~ gammadot^q`` there.

    ``phi_J_err = hypot(phi_J_err_stat, phi_J_err_sys)``: statistical error
    (from the errors of ``p``) and interpolation error (module docstring).
    ``method`` is ``"curvature"``, ``"exponent"`` or ``"configured"``;
    ``phi_used`` the densities the crossing was interpolated from.
    """

    phi_J: float
    phi_J_err: float
    q: float
    q_err: float
    method: str
    phi_J_err_stat: float = np.nan
    phi_J_err_sys: float = np.nan
    phi_used: tuple = ()


def phi_J_from_curvature(phi, gammadot, p, p_err, n_lowest=N_LOWEST, window=WINDOW,
                         degree=DEGREE):
    """``phi_J`` where the curvature of ``ln p`` vs ``ln gammadot`` crosses zero.

    ``p[i, k]`` at ``phi[i]``, ``gammadot[k]``. Negative curvature means below
    jamming, positive above (module docstring). Raises ``ValueError`` if the
    curvature does not change sign over the densities given.
    """
    loc = local_exponents(phi, gammadot, p, p_err, n_lowest)
    try:
        phi_J, stat, sys, _, used = _crossing(
            loc.phi, loc.curvature, loc.curvature_err, True, window, degree)
    except ValueError as exc:
        raise ValueError(f"curvature criterion for phi_J: {exc} "
                         "(densities do not bracket jamming)") from None
    err = float(np.hypot(stat, sys))
    q, q_err, dq = _line_value(loc.phi, loc.q, loc.q_err, used, phi_J)
    q_err = float(np.hypot(q_err, dq * err))
    return JammingEstimate(phi_J, err, q, q_err, "curvature", stat, sys,
                           tuple(float(v) for v in loc.phi[used]))


def phi_J_from_exponent(phi, gammadot, p, p_err, q_ref, q_ref_err=0.0,
                        n_lowest=N_LOWEST, window=WINDOW, degree=DEGREE):
    """``phi`` where the small-shear-rate exponent of ``p`` equals ``q_ref``.

    The exponent ``q(phi)`` is that of a pure power law fitted to the lowest
    ``n_lowest`` shear rates (same definition as the ``q`` returned by
    :func:`phi_J_from_curvature`). ``q(phi)`` decreases with ``phi``; the
    crossing of ``q(phi) - q_ref`` is interpolated like the curvature's. The
    statistical error includes ``q_ref_err / |dq/dphi|`` in quadrature.
    Raises ``ValueError`` if ``q_ref`` is outside the range of ``q(phi)``.
    """
    if not np.isfinite(q_ref):
        raise ValueError("q_ref must be finite")
    loc = local_exponents(phi, gammadot, p, p_err, n_lowest)
    try:
        phi_J, stat, sys, slope, used = _crossing(
            loc.phi, loc.q - q_ref, loc.q_err, False, window, degree)
    except ValueError as exc:
        raise ValueError(f"equal-exponent criterion for q_ref = {q_ref:.4g}: {exc} "
                         "(q_ref outside the exponents over the densities given)") from None
    stat = float(np.hypot(stat, q_ref_err / abs(slope)))
    # q at this phi_J is q_ref by construction; its error is that of q_ref.
    return JammingEstimate(phi_J, float(np.hypot(stat, sys)), float(q_ref), float(q_ref_err),
                           "exponent", stat, sys, tuple(float(v) for v in loc.phi[used]))


def exponent_at(phi_target, phi, gammadot, p, p_err, n_lowest=N_LOWEST, window=WINDOW,
                phi_target_err=0.0):
    """Small-shear-rate exponent ``q`` at a given density, with its error.

    Interpolated by a weighted line through the ``window`` densities on
    each side of ``phi_target`` (used for configured ``phi_J``); an error of
    ``phi_target`` adds ``|dq/dphi| phi_target_err`` in quadrature.
    """
    loc = local_exponents(phi, gammadot, p, p_err, n_lowest)
    if not loc.phi[0] <= phi_target <= loc.phi[-1]:
        raise ValueError(f"phi = {phi_target} is outside the densities with data "
                         f"[{loc.phi[0]}, {loc.phi[-1]}]")
    k = int(np.searchsorted(loc.phi, phi_target))
    k = min(max(k, 1), loc.phi.size - 1)
    used = np.arange(max(0, k - window), min(loc.phi.size, k + window))
    q, q_err, dq = _line_value(loc.phi, loc.q, loc.q_err, used, phi_target)
    return q, float(np.hypot(q_err, dq * phi_target_err))


def _configured_value(value):
    """A configured phi_J: a number or ``(value, error)``."""
    if np.ndim(value) == 0:
        return float(value), np.nan
    value, err = value
    return float(value), float(err)


def jamming_dataset(ds, reference_alpha=1.0, configured=None, curvature_alphas=None,
                    n_lowest=N_LOWEST, window=WINDOW, degree=DEGREE, variable="p"):
    """``phi_J`` along ``alpha`` from a Dataset of pressures, for ``phi_J.nc``.

    ``ds`` has ``p`` and ``p_err`` (names from ``variable``) with dimensions
    ``alpha, phi, gammadot`` (missing runs ``nan``). For each ``alpha``:

    - a configured value (``configured[alpha]``: ``phi_J`` or ``(phi_J,
      error)``) is used as given, ``method = "configured"``, ``configured =
      True``; ``q`` is the fitted exponent there if the data allow, else nan;
    - otherwise the reference alpha, and every ``alpha`` in
      ``curvature_alphas`` (default: the reference only), uses the curvature
      criterion;
    - every other ``alpha`` uses the equal-exponent criterion with ``q_ref``,
      the exponent of the reference alpha at its (determined or configured)
      ``phi_J``.

    A ``phi_J`` that cannot be determined raises ``ValueError`` naming the
    alpha (configure it to proceed). Returns a Dataset over ``alpha`` with
    ``phi_J, phi_J_err (= hypot(phi_J_err_stat, phi_J_err_sys)), q, q_err,
    method`` (string) and ``configured`` (bool); ``q_ref`` and the settings
    are attributes.
    """
    configured = {} if configured is None else dict(configured)
    curvature_alphas = [reference_alpha] if curvature_alphas is None else list(curvature_alphas)
    for name in (variable, f"{variable}_err"):
        if name not in ds.data_vars:
            raise ValueError(f"dataset has no variable {name!r}")
    ds = ds.sortby("phi")          # the crossing search walks phi upwards
    pv = ds[variable].transpose("alpha", "phi", "gammadot")
    pe = ds[f"{variable}_err"].transpose("alpha", "phi", "gammadot")
    alphas = np.asarray(ds["alpha"].values, dtype=np.float64)
    phi = np.asarray(ds["phi"].values, dtype=np.float64)
    g = np.asarray(ds["gammadot"].values, dtype=np.float64)

    def lookup(mapping_keys, a):
        return next((k for k in mapping_keys if np.isclose(k, a, rtol=0, atol=1e-9)), None)

    def data(a):
        i = int(np.argmin(np.abs(alphas - a)))
        return phi, g, pv.values[i], pe.values[i]

    def determine(a, q_ref=None, q_ref_err=0.0):
        key = lookup(configured, a)
        if key is not None:
            value, err = _configured_value(configured[key])
            try:
                q, q_err = exponent_at(value, *data(a), n_lowest=n_lowest, window=window,
                                       phi_target_err=0.0 if np.isnan(err) else err)
            except ValueError:
                q, q_err = np.nan, np.nan
            return JammingEstimate(value, err, q, q_err, "configured")
        try:
            if lookup(curvature_alphas, a) is not None or q_ref is None:
                return phi_J_from_curvature(*data(a), n_lowest=n_lowest, window=window,
                                            degree=degree)
            return phi_J_from_exponent(*data(a), q_ref, q_ref_err, n_lowest=n_lowest,
                                       window=window, degree=degree)
        except ValueError as exc:
            raise ValueError(f"phi_J at alpha = {a:g}: {exc}; configure it to proceed") from None

    if lookup(alphas, reference_alpha) is None:
        raise ValueError(f"reference alpha = {reference_alpha:g} is not in the dataset")
    ref = determine(reference_alpha)
    if not np.isfinite(ref.q):
        raise ValueError(f"exponent q at the reference phi_J (alpha = {reference_alpha:g}) "
                         "could not be determined")
    results = [ref if np.isclose(a, reference_alpha, rtol=0, atol=1e-9)
               else determine(a, ref.q, ref.q_err) for a in alphas]

    def col(key):
        return np.array([getattr(r, key) for r in results])

    def var(values, units, long_name):
        return xr.DataArray(values, dims=["alpha"], coords={"alpha": ds["alpha"]},
                            attrs={"units": units, "long_name": long_name})

    out = xr.Dataset({
        "phi_J": var(col("phi_J"), "1", "jamming packing fraction phi_J(alpha)"),
        "phi_J_err": var(col("phi_J_err"), "1",
                         "one-sigma error of phi_J, hypot(stat, sys) (nan if configured without one)"),
        "phi_J_err_stat": var(col("phi_J_err_stat"), "1",
                              "statistical part of phi_J_err (from the errors of p)"),
        "phi_J_err_sys": var(col("phi_J_err_sys"), "1",
                             "interpolation part of phi_J_err (from wider interpolation stencils)"),
        "q": var(col("q"), "1", "exponent q of p ~ gammadot^q at phi_J (small shear rates)"),
        "q_err": var(col("q_err"), "1", "one-sigma error of q"),
        "method": var(col("method").astype(str), "",
                      "how phi_J was obtained: curvature, exponent or configured"),
        "configured": var(col("method") == "configured", "1",
                          "True if phi_J was taken from the configuration"),
    })
    out.attrs = {
        "title": "jamming density per aspect ratio",
        "reference_alpha": float(reference_alpha),
        "q_ref": float(ref.q),
        "q_ref_err": float(ref.q_err),
        "n_lowest": int(n_lowest),
        "window": int(window),
        "degree": int(degree),
        "method_curvature": ("zero of the curvature d2 ln p / d(ln gammadot)2 of a weighted "
                             "quadratic over the lowest n_lowest shear rates, interpolated by "
                             "a weighted polynomial of the given degree through the window "
                             "densities on each side of the sign change"),
        "method_exponent": ("density where the exponent of a pure power law p ~ gammadot^q "
                            "over the lowest n_lowest shear rates equals q_ref"),
    }
    return out
