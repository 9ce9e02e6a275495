"""Errors of time averages that cover: the Gamma method with an automatic
window, recomputed from a run's stored series (docs/errors.md).

The engine reports each summary value with a blocking error
(timeseries/errors.py: Lee et al.'s block length, at least 8 blocks).
Issue #29 measured those errors 1.2-2.4 times smaller than the spread of
sixteen seeds near phi_J at N = 256: with 100 samples a run holds only some
ten blocks, and the block length the criterion accepts is shorter than the
correlation time. This module estimates the error anew from the series a run
file keeps (``<name>_series``), at aggregation, so that no finished run has
to rerun (timeseries/ is part of the engine's source digest,
engine/sources.py; this module is not).

**The estimator** (U. Wolff, Comput. Phys. Commun. 156, 143 (2004), "Monte
Carlo errors with less errors"). A summary value is ``F = f(a_1 .. a_m)`` of
the means ``a_i`` of ``m`` series of ``n`` samples. Its fluctuation is
projected onto one series with the gradient at the means,

    y_t = sum_i  df/da_i (x_i,t - a_i),                                    (E1)

(the derivatives by central differences; for ``F`` a mean, ``y`` is the
series itself), whose autocorrelation function is

    Gamma(t) = 1/(n - t) sum_{s=1}^{n-t} y_s y_{s+t},   rho(t) = Gamma(t)/Gamma(0).   (E2)

The integrated autocorrelation time summed up to a window ``W``,

    tau_int(W) = 1/2 + sum_{t=1}^{W} rho(t),                               (E3)

is cut at the first ``W`` where the truncation bias, estimated for an
exponential decay ``exp(-t/tau_W)`` with ``tau_W = S / ln((2 tau_int(W) +
1) / (2 tau_int(W) - 1))``, falls below the statistical noise of the sum:

    g(W) = exp(-W / tau_W) - tau_W / sqrt(W n) < 0.                        (E4)

**Two windows** (the conservative choice). Wolff's standard ``S = 1.5``
cuts a small slow component off: on a fast plus a slow AR(1) (tau 1.5 and
40 samples, the slow part 20 % of the variance, 4096 samples) it covers the
true mean 59 % of the time instead of 68 %. A window twice as long (``S =
3``) sees it, but in a series of 100 samples, a few correlation times
long, it sums the noisy negative tail of ``rho`` and comes out smaller. The
error reported is the larger of the two,

    err(F) = max over S in {1.5, 3} of err_S(F),                           (E4')

which covers 0.68-0.70 of AR(1) series and 0.68 of the slow component
(docs/errors.md has the table; tests/test_errors.py asserts it).

With the bias of the estimated mean removed to first order (Wolff's
correction),

    C(W) = (Gamma(0) + 2 sum_{t=1}^{W} Gamma(t)) (1 + (2W + 1)/n),
    err(F) = sqrt(C(W) / n),   tau_int = C(W) / (2 Gamma(0)).               (E5)

**The error of the error** (Madras & Sokal, J. Stat. Phys. 50, 109 (1988)):
``delta tau_int / tau_int = sqrt(2 (2W + 1) / n)``, so

    delta err / err = sqrt((2W + 1) / (2 n)),   dof = n / (2W + 1),        (E6)

``dof`` the degrees of freedom of a chi-square variable of the same
relative spread (what the ensemble of replicas pools, analysis/replicas.py).

**Reliable** means, for the window that gave the error: it was found
(``g(W) < 0`` for some ``W < n / 2``; else ``W = n / 2`` is used) and the
error is known to ``delta err / err <= RELATIVE_PRECISION`` (0.25, about the
half-width of the band 0.8-1.25 that issue #29 asks the spread over the
error to fall in). A slow component the series is too short to resolve
cannot be seen by any single-run estimator; (E6) flags the runs too short for
the correlation they do show. Where replicas exist, their spread decides
(analysis/replicas.py).

Tests: tests/test_errors.py (coverage on AR(1) series and on a fast plus a
slow AR(1) with a 26 times longer correlation time; Wolff's window alone and
the engine's blocking error on the same kinds of series; short series
flagged; the error of a ratio); tests/test_run_viewer.py (every summary
value of a real run file recomputed).
"""
import math

import numpy as np

from .observables import QUANTITIES, scene_of

#: Wolff's S (the window's ratio to the exponential autocorrelation time) of
#: the two windows: his standard 1.5 and a window twice as long.
S_TAUS = (1.5, 3.0)
#: An error is reliable when its relative error (E6) is at most this.
RELATIVE_PRECISION = 0.25


class ErrorEstimateError(ValueError):
    """Series the estimator cannot take (one-line message)."""


def autocorrelation(y):
    """``Gamma(t)`` of eq. (E2) for ``t = 0 .. n-1`` of a series of mean zero
    (by FFT, zero-padded so that it is the direct sum)."""
    n = y.shape[0]
    size = 1 << int(2 * n - 1).bit_length()
    spectrum = np.fft.rfft(y, size)
    sums = np.fft.irfft(spectrum * np.conj(spectrum), size)[:n]
    return sums / np.arange(n, 0, -1)


def window(gamma, n, s_tau):
    """The window ``W`` of eq. (E4) for the autocorrelation ``gamma``, or
    ``None`` where ``g(W)`` stays positive up to ``W = n // 2``."""
    most = max(1, n // 2)
    rho = gamma[1:most + 1] / gamma[0]
    W = np.arange(1, rho.shape[0] + 1)
    tau_int = 0.5 + np.cumsum(rho)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        tau_w = np.where(tau_int > 0.5,
                         s_tau / np.log((2.0 * tau_int + 1.0) / (2.0 * tau_int - 1.0)),
                         np.finfo(float).tiny)
        g = np.exp(-W / tau_w) - tau_w / np.sqrt(W * n)
    below = np.flatnonzero(g < 0)
    return int(W[below[0]]) if below.shape[0] else None


def gamma_error(y, s_taus=None):
    """Error of the mean of one series by eqs. (E2)-(E6), the larger of the
    errors with the windows of ``s_taus`` (default ``S_TAUS``; module
    docstring, "Two windows").

    Returns ``(error, tau_int, window, dof, relative_error, window_found)``
    of the window that gave it; a constant series gives error 0, ``tau_int``
    0.5. Where no window gives a positive variance (a short series with a
    strongly negative autocorrelation), the error of uncorrelated samples,
    with ``window_found`` False (so: unreliable)."""
    y = np.asarray(y, dtype=np.float64)
    n = y.shape[0] if y.ndim == 1 else 0
    if y.ndim != 1 or n < 4:
        raise ErrorEstimateError(f"the Gamma method needs a 1-d series of at least 4 samples, "
                                 f"got shape {y.shape}")
    if not np.all(np.isfinite(y)):
        return math.nan, math.nan, 0, 0.0, math.nan, False
    y = y - y.mean()
    gamma = autocorrelation(y)
    if gamma[0] <= 0.0:
        return 0.0, 0.5, 0, float(n), 0.0, True
    best = None
    for s_tau in (S_TAUS if s_taus is None else s_taus):
        found = window(gamma, n, s_tau)
        W = found if found is not None else max(1, n // 2)
        C = (gamma[0] + 2.0 * gamma[1:W + 1].sum()) * (1.0 + (2.0 * W + 1.0) / n)
        if C <= 0.0:
            # A sum of Gamma(t) that is not positive (a short series whose
            # negative tail outweighs Gamma(0)) determines no error.
            continue
        result = (math.sqrt(C / n), C / (2.0 * gamma[0]), W, n / (2.0 * W + 1.0),
                  math.sqrt((2.0 * W + 1.0) / (2.0 * n)), found is not None)
        if best is None or result[0] > best[0]:
            best = result
    if best is None:
        # No window gives a positive variance: the error of uncorrelated
        # samples (W = 0), flagged as not found, hence unreliable.
        return (math.sqrt(gamma[0] / n), 0.5, 0, float(n), math.sqrt(1.0 / (2.0 * n)),
                False)
    return best


def projected(function, series):
    """Value ``f(means)`` and the projected series ``y`` of eq. (E1):
    ``series`` are 1-d arrays of equal length, ``function`` takes their means
    (scalars) and returns a scalar."""
    arrays = [np.asarray(s, dtype=np.float64) for s in series]
    n = arrays[0].shape[0]
    if any(a.shape != (n,) for a in arrays):
        raise ErrorEstimateError("the Gamma method needs 1-d series of equal length")
    means = np.array([a.mean() for a in arrays])
    with np.errstate(divide="ignore", invalid="ignore"):
        value = float(function(*means))
        y = np.zeros(n)
        for i, a in enumerate(arrays):
            spread = float(np.std(a))
            if spread == 0.0:
                continue
            h = 1e-6 * max(spread, abs(means[i]))
            up, down = means.copy(), means.copy()
            up[i] += h
            down[i] -= h
            slope = (float(function(*up)) - float(function(*down))) / (2.0 * h)
            y += slope * (a - means[i])
    return value, y


def estimate(function, series, s_taus=None):
    """``function`` of the means of ``series`` with its error by the Gamma
    method (module docstring). Returns a dict: ``value``, ``error``,
    ``tau_int`` (in samples), ``window``, ``dof``, ``relative_error`` (E6),
    ``reliable``."""
    value, y = projected(function, series)
    error, tau, W, dof, relative, found = gamma_error(y, s_taus)
    reliable = bool(found and np.isfinite(relative) and relative <= RELATIVE_PRECISION)
    return {"value": value, "error": error, "tau_int": tau, "window": W, "dof": dof,
            "relative_error": relative, "reliable": reliable}


def mean_error(x, s_taus=None):
    """The mean of ``x`` with its Gamma-method error (``estimate``)."""
    return estimate(lambda m: m, [x], s_taus)


def _columns(ds, needs):
    """The series ``needs`` of a run file as 1-d columns, and a function that
    turns their means back into the dict ``QUANTITIES`` reads."""
    columns, layout = [], []
    for key in needs:
        values = np.asarray(ds[f"{key}_series"].values, dtype=np.float64)
        if values.ndim == 1:
            layout.append((key, len(columns), None))
            columns.append(values)
        else:
            flat = values.reshape(values.shape[0], -1)
            layout.append((key, len(columns), values.shape[1:]))
            columns += [flat[:, j] for j in range(flat.shape[1])]

    def unpack(means):
        return {key: (means[i] if shape is None
                      else np.asarray(means[i:i + int(np.prod(shape))]).reshape(shape))
                for key, i, shape in layout}
    return columns, unpack


def run_estimates(ds):
    """Every summary value of one run file (an ``xarray.Dataset`` with its
    ``<name>_series``) re-estimated by the Gamma method: name -> the dict of
    ``estimate``. Values whose series the file lacks, and values the file does
    not hold, are left out; for a sphere run ``W`` (NaN in the file) too."""
    g, n = scene_of(ds)
    out = {}
    for name, (needs, function) in QUANTITIES.items():
        if name not in ds or not all(f"{k}_series" in ds for k in needs):
            continue
        if not np.isfinite(float(ds[name].values)):
            continue
        columns, unpack = _columns(ds, needs)
        if columns[0].shape[0] < 4:
            continue
        out[name] = estimate(lambda *m, f=function, u=unpack: f(u(m), g, n), columns)
    return out
