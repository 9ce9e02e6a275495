"""Extrapolation to vanishing shear rate (docs/model.md, section 6.1; pure numpy/scipy).

At fixed ``(alpha, phi)`` a measured quantity ``Q(gammadot)`` with statistical
errors ``s_k`` is fitted to

    Q(gammadot) = Q0 + a * gammadot**b,        b > 0,

and ``Q0`` is the ``gammadot -> 0`` value. The fit minimises

    chi2 = sum_k ( (Q_k - Q0 - a gammadot_k**b) / s_k )**2

with ``scipy.optimize.curve_fit(sigma=s, absolute_sigma=True)``: the errors
are taken as absolute one-sigma errors (they come from the batch-means
analysis of ``timeseries.errors``), so the parameter covariance is
``(J^T W J)^-1`` at the minimum, ``W = diag(1/s_k^2)``, and is *not* rescaled
by ``chi2/dof``. ``chi2`` and ``dof = n - 3`` are reported so that a poor fit
can be seen.

**Method.**

- Conditioning: shear rates span many decades (``1e-8 .. 1e-4``), so the fit
  is done in the scaled variable ``x = gammadot / g_ref`` with
  ``g_ref = max(gammadot)``, ``Q = Q0 + A x**b``; then ``a = A g_ref**-b`` and
  the covariance is transformed with the Jacobian of ``(Q0, A, b) -> (Q0, a, b)``.
- Starting values: the model is linear in ``(Q0, A)`` at fixed ``b``, so a
  grid over ``b`` (log-spaced within the bounds) is scanned, ``(Q0, A)``
  solved by weighted linear least squares at each ``b``, and the grid point
  of lowest ``chi2`` starts the nonlinear fit. This avoids the local minima
  and the runaway ``a`` that arbitrary starts give.
- Bounds ``b_bounds`` (default ``(1e-3, 10)``) keep ``b > 0``. A fit whose
  ``b`` ends on a bound, whose optimiser fails, or whose parameters are not
  all determined (rank-deficient Jacobian, e.g. ``a = 0`` leaves ``b``
  free) is returned with ``converged = False`` (values from the best point
  found; errors ``nan`` when the covariance does not exist).

Tests: ``tests/test_fits.py`` (recovery of known parameters, coverage of the
stated errors over many noisy synthetic data sets, input validation, the
Dataset-level fit and its netCDF round trip).
"""
from dataclasses import dataclass, field
import math
import warnings

import numpy as np
import xarray as xr
from scipy.optimize import OptimizeWarning, curve_fit

from .lsq import weighted_least_squares

#: Fewest points a fit of three parameters is allowed on (leaves dof >= 1).
MIN_POINTS = 4

#: Default bounds of the exponent b.
B_BOUNDS = (1e-3, 10.0)

#: Number of grid values of b scanned for the starting point.
N_B_GRID = 80

PARAMS = ("Q0", "a", "b")

#: The quantities ``python -m analysis extrapolate`` fits (where the runs have
#: them): those the figures show at gammadot -> 0 (docs/figures.md, figs 3c, 6,
#: 11) and gRT for the study's -gRT0 (analysis/study.yaml, S7).
EXTRAPOLATED = ("W", "v_over_w", "frac_T", "frac_X", "frac_R", "wz_over_gammadot", "p",
                "gRT")


#: The variables of the fit of a quantity ``X`` in ``extrapolations.nc``, by
#: suffix: ``X_0``, ``X_0_err``, ... (:func:`fit_dataset`, :func:`fit_variable`).
FIT_PARTS = ("0", "0_err", "a", "a_err", "b", "b_err", "cov", "chi2", "dof", "n",
             "converged", "unreliable", "birge")


def fit_variable(name, part):
    """The name of the variable holding part ``part`` (of ``FIT_PARTS``) of
    the fit of ``name`` in ``extrapolations.nc``: ``fit_variable("W", "0")``
    is ``W_0``."""
    if part not in FIT_PARTS:
        raise ValueError(f"no fit part {part!r}: one of {', '.join(FIT_PARTS)}")
    return f"{name}_{part}"


def power_law(gammadot, Q0, a, b):
    """``Q0 + a * gammadot**b`` (the fitted curve), elementwise."""
    return Q0 + a * np.asarray(gammadot, dtype=np.float64) ** b


@dataclass(frozen=True)
class PowerLawFit:
    """Result of a fit ``Q = Q0 + a * gammadot**b``.

    ``cov`` is the 3x3 covariance of ``(Q0, a, b)`` (read-only array).
    ``chi2`` is the weighted sum of squared residuals, ``dof = n - 3``.
    """

    Q0: float
    Q0_err: float
    a: float
    a_err: float
    b: float
    b_err: float
    chi2: float
    dof: int
    converged: bool
    n: int
    cov: np.ndarray = field(repr=False, compare=False)

    def evaluate(self, gammadot):
        """The fitted curve ``Q0 + a * gammadot**b`` at ``gammadot``."""
        return power_law(gammadot, self.Q0, self.a, self.b)

    def evaluate_err(self, gammadot):
        """One-sigma error of the fitted curve at ``gammadot``.

        Linear propagation with the full covariance:
        ``var = g C g^T``, ``g = (1, gammadot**b, a gammadot**b ln gammadot)``.
        """
        g = np.asarray(gammadot, dtype=np.float64)
        gb = g**self.b
        grad = np.stack([np.ones_like(g), gb, self.a * gb * np.log(g)], axis=-1)
        var = np.einsum("...i,ij,...j->...", grad, self.cov, grad)
        return np.sqrt(np.maximum(var, 0.0))


def _validate(gammadot, Q, Q_err):
    """Check the inputs of a fit; return them as float arrays."""
    g = np.asarray(gammadot, dtype=np.float64)
    y = np.asarray(Q, dtype=np.float64)
    s = np.asarray(Q_err, dtype=np.float64)
    if g.ndim != 1 or y.shape != g.shape or s.shape != g.shape:
        raise ValueError(
            f"gammadot, Q and Q_err must be 1-d of equal length, got shapes "
            f"{g.shape}, {y.shape}, {s.shape}")
    if g.size < MIN_POINTS:
        raise ValueError(
            f"fit of Q0 + a*gammadot**b needs at least {MIN_POINTS} points, got {g.size}")
    for name, arr in (("gammadot", g), ("Q", y), ("Q_err", s)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} contains non-finite values")
    if np.any(g <= 0):
        raise ValueError("gammadot must be positive")
    if np.any(s <= 0):
        raise ValueError("Q_err must be positive (statistical errors of Q)")
    if np.unique(g).size < MIN_POINTS:
        raise ValueError(f"fit needs at least {MIN_POINTS} distinct shear rates")
    return g, y, s


def _linear_at_fixed_b(x, y, s, b):
    """Weighted least squares for (Q0, A) at fixed b; returns (Q0, A, chi2)."""
    coef, _, chi2 = weighted_least_squares(np.stack([np.ones_like(x), x**b], axis=1), y, s)
    return coef[0], coef[1], chi2


def fit_power_law(gammadot, Q, Q_err, b_bounds=B_BOUNDS):
    """Fit ``Q = Q0 + a * gammadot**b`` weighted by the errors ``Q_err``.

    Parameters
    ----------
    gammadot, Q, Q_err : 1-d arrays of equal length (at least 4 points)
        Shear rates (> 0), values and their one-sigma errors (> 0).
    b_bounds : (float, float)
        Bounds of the exponent, ``0 < b_lo < b_hi``.

    Returns
    -------
    PowerLawFit

    Raises ``ValueError`` naming the problem for fewer than 4 points,
    non-finite values, non-positive errors or non-positive shear rates.
    See the module docstring for the method.
    """
    g, y, s = _validate(gammadot, Q, Q_err)
    b_lo, b_hi = float(b_bounds[0]), float(b_bounds[1])
    if not 0 < b_lo < b_hi:
        raise ValueError(f"b_bounds must satisfy 0 < b_lo < b_hi, got {b_bounds}")

    g_ref = g.max()
    x = g / g_ref

    # Starting point: profile chi2 over a grid of b (linear in Q0, A).
    grid = np.geomspace(b_lo, b_hi, N_B_GRID)
    scans = [_linear_at_fixed_b(x, y, s, b) for b in grid]
    k = int(np.argmin([c for *_, c in scans]))
    p0 = [scans[k][0], scans[k][1], grid[k]]

    def model(xx, Q0, A, b):
        return Q0 + A * xx**b

    def jac(xx, Q0, A, b):
        xb = xx**b
        return np.stack([np.ones_like(xx), xb, A * xb * np.log(xx)], axis=1)

    converged = True
    with warnings.catch_warnings():
        warnings.simplefilter("error", OptimizeWarning)
        try:
            popt, _ = curve_fit(
                model, x, y, p0=p0, sigma=s, absolute_sigma=True, jac=jac,
                bounds=([-np.inf, -np.inf, b_lo], [np.inf, np.inf, b_hi]))
        except (RuntimeError, OptimizeWarning, ValueError):
            popt = np.asarray(p0, dtype=np.float64)
            converged = False

    Q0, A, b = (float(v) for v in popt)
    chi2 = float(np.sum(((y - model(x, Q0, A, b)) / s) ** 2))
    # Keep the grid start if the optimiser wandered off to a worse chi2.
    if chi2 > scans[k][2] * (1 + 1e-9) + 1e-12:
        Q0, A, b = (float(v) for v in p0)
        chi2 = scans[k][2]
        converged = False
    # Covariance (J^T W J)^-1 at the minimum -- what curve_fit reports with
    # absolute_sigma=True -- computed here because curve_fit's pseudo-inverse
    # hides an undetermined parameter
    # (e.g. b when a = 0) behind a tiny error. Columns are normalised first
    # so that the rank test does not depend on the parameters' scales.
    Jw = jac(x, Q0, A, b) / s[:, None]
    norms = np.linalg.norm(Jw, axis=0)
    if np.all(norms > 0) and np.linalg.cond(Jw / norms) < 1e10:
        Jn = Jw / norms
        pcov = np.linalg.inv(Jn.T @ Jn) / np.outer(norms, norms)
    else:
        pcov = np.full((3, 3), np.nan)
    if not np.all(np.isfinite(pcov)):
        converged = False
    # An exponent pinned on a bound means the minimum was not found inside.
    if np.isclose(b, b_lo, rtol=1e-6) or np.isclose(b, b_hi, rtol=1e-6):
        converged = False

    # (Q0, A, b) -> (Q0, a, b) with a = A g_ref**-b.
    scale = g_ref ** (-b)
    a = A * scale
    T = np.array([[1.0, 0.0, 0.0],
                  [0.0, scale, -a * np.log(g_ref)],
                  [0.0, 0.0, 1.0]])
    cov = T @ pcov @ T.T
    cov.setflags(write=False)
    err = np.sqrt(np.where(np.diag(cov) >= 0, np.diag(cov), np.nan))
    return PowerLawFit(Q0=Q0, Q0_err=float(err[0]), a=float(a), a_err=float(err[1]),
                       b=b, b_err=float(err[2]), chi2=chi2, dof=g.size - 3,
                       converged=bool(converged), n=int(g.size), cov=cov)


def _units_of_a(units):
    """Units of ``a`` in ``Q0 + a gammadot**b``: [Q] t0**b (gammadot in 1/t0)."""
    if units in (None, "", "1"):
        return "t0^b"
    return f"({units}) t0^b"


def fit_dataset(ds, dim="gammadot", variables=None, b_bounds=B_BOUNDS):
    """Fit ``X = X_0 + X_a * gammadot**X_b`` for every variable along ``dim``.

    Every data variable ``X`` of ``ds`` that has the dimension ``dim`` and a
    companion ``X_err`` (its statistical error) is fitted separately for each
    point of the other dimensions (typically ``alpha``, ``phi``), with
    :func:`fit_power_law`. ``variables`` restricts the list.

    Points where ``X`` or ``X_err`` is not finite (runs that are missing) are
    left out; a slice with fewer than 4 points left gives ``nan`` parameters,
    ``X_converged = False``. Other bad input (non-positive errors, a
    non-positive ``gammadot`` coordinate) raises ``ValueError`` naming the
    variable and the coordinates.

    Returns a Dataset over the other dimensions with, for each ``X``:
    ``X_0, X_0_err, X_a, X_a_err, X_b, X_b_err`` (values and one-sigma errors),
    ``X_cov`` (covariance of ``(Q0, a, b)`` over ``fit_param x fit_param2``),
    ``X_chi2, X_dof, X_n, X_converged``, ``X_unreliable`` (points whose
    ``X_reliable`` is 0, docs/errors.md) and ``X_birge``: where such points
    are used, the errors and covariance are multiplied by ``sqrt(max(1,
    chi2/dof))`` (errors not trusted as absolute), else ``X_birge = 1``;
    each with ``units`` and ``long_name`` attributes; suitable for
    ``extrapolations.nc``.
    """
    if dim not in ds.dims:
        raise ValueError(f"dataset has no dimension {dim!r}")
    g = np.asarray(ds[dim].values, dtype=np.float64)
    if not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise ValueError(f"coordinate {dim!r} must be finite and positive")
    if variables is None:
        variables = [name for name in ds.data_vars
                     if dim in ds[name].dims and f"{name}_err" in ds.data_vars]
    else:
        for name in variables:
            if name not in ds.data_vars or f"{name}_err" not in ds.data_vars:
                raise ValueError(f"variable {name!r} or its error {name}_err is missing")

    out = {}
    for name in variables:
        val = ds[name].transpose(..., dim)
        err = ds[f"{name}_err"].broadcast_like(val).transpose(*val.dims)
        other = [d for d in val.dims if d != dim]
        shape = tuple(val.sizes[d] for d in other)
        Y = val.values.reshape(-1, g.size)
        S = err.values.reshape(-1, g.size)
        res = {key: np.full(Y.shape[0], np.nan) for key in
               ("Q0", "Q0_err", "a", "a_err", "b", "b_err", "chi2")}
        dof = np.zeros(Y.shape[0], dtype=np.int64)
        npts = np.zeros(Y.shape[0], dtype=np.int64)
        R = (ds[f"{name}_reliable"].broadcast_like(val).transpose(*val.dims).values
             .reshape(-1, g.size) if f"{name}_reliable" in ds.data_vars
             else np.ones_like(Y))
        unreliable = np.zeros(Y.shape[0], dtype=np.int64)
        birge = np.ones(Y.shape[0])
        conv = np.zeros(Y.shape[0], dtype=bool)
        cov = np.full((Y.shape[0], 3, 3), np.nan)
        for row in range(Y.shape[0]):
            keep = np.isfinite(Y[row]) & np.isfinite(S[row])
            npts[row] = keep.sum()
            if npts[row] < MIN_POINTS:
                continue
            try:
                fit = fit_power_law(g[keep], Y[row, keep], S[row, keep], b_bounds)
            except ValueError as exc:
                where = dict(zip(other, np.unravel_index(row, shape))) if shape else {}
                coords = {d: val[d].values[i].item() for d, i in where.items()}
                raise ValueError(f"fit of {name} at {coords}: {exc}") from None
            for key in res:
                res[key][row] = getattr(fit, key)
            dof[row], conv[row], cov[row] = fit.dof, fit.converged, fit.cov
            # Points whose error is flagged unreliable (docs/errors.md): the
            # errors are not trusted as absolute, so the parameter errors take
            # the Birge factor sqrt(max(1, chi2/dof)).
            unreliable[row] = int(np.sum(R[row, keep] < 0.5))
            if unreliable[row] and fit.dof > 0 and np.isfinite(fit.chi2):
                birge[row] = math.sqrt(max(1.0, fit.chi2 / fit.dof))
                for key in ("Q0_err", "a_err", "b_err"):
                    res[key][row] *= birge[row]
                cov[row] = cov[row] * birge[row] ** 2

        coords = {d: val[d] for d in other if d in val.coords}
        units = ds[name].attrs.get("units", "1")
        long_name = ds[name].attrs.get("long_name", name)

        def put(key, data, unit, text, dims=other):
            out[fit_variable(name, key)] = xr.DataArray(
                data.reshape(shape + data.shape[1:]), dims=dims, coords=coords,
                attrs={"units": unit, "long_name": text})

        put("0", res["Q0"], units, f"{long_name}, extrapolated to gammadot -> 0 (Q0)")
        put("0_err", res["Q0_err"], units, f"one-sigma error of {name}_0")
        put("a", res["a"], _units_of_a(units), f"amplitude a of {name} = Q0 + a gammadot^b")
        put("a_err", res["a_err"], _units_of_a(units), f"one-sigma error of {name}_a")
        put("b", res["b"], "1", f"exponent b of {name} = Q0 + a gammadot^b")
        put("b_err", res["b_err"], "1", f"one-sigma error of {name}_b")
        put("cov", cov, "mixed", f"covariance of ({name}_0, {name}_a, {name}_b)",
            dims=other + ["fit_param", "fit_param2"])
        put("chi2", res["chi2"], "1", f"weighted chi-square of the fit of {name}")
        put("dof", dof, "1", f"degrees of freedom of the fit of {name} (n - 3)")
        put("n", npts, "1", f"number of shear rates in the fit of {name}")
        put("converged", conv, "1", f"whether the fit of {name} converged")
        put("unreliable", unreliable, "1",
            f"points of the fit of {name} whose error is flagged unreliable")
        put("birge", birge, "1", f"factor sqrt(max(1, chi2/dof)) on the errors of the fit of "
                                 f"{name} (1 where every point's error is reliable)")

    result = xr.Dataset(out).assign_coords(fit_param=list(PARAMS), fit_param2=list(PARAMS))
    result.attrs = {
        "title": "extrapolations to vanishing shear rate",
        "model": "X = X_0 + X_a * gammadot**X_b, X_b > 0",
        "method": ("weighted least squares (scipy curve_fit, absolute_sigma=True) on the "
                   "statistical errors X_err; start from a grid over b with linear "
                   "least squares for X_0, X_a; errors from the covariance, not rescaled "
                   "by chi2/dof, except where points' errors are flagged unreliable "
                   "(X_unreliable > 0): then times X_birge = sqrt(max(1, chi2/dof))"),
        "b_bounds": list(map(float, b_bounds)),
    }
    return result
