"""Synthetic series with known statistics, for the tests of timeseries/."""
import numpy as np


def ar1(n, phi, rng):
    """AR(1) series x_t = phi x_{t-1} + e_t with unit innovations, started
    in its stationary distribution; the error of its mean is
    sqrt(var (1 + phi)/(1 - phi) / n), var = 1/(1 - phi^2)."""
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0] / np.sqrt(1 - phi * phi)
    for t in range(1, n):
        x[t] = phi * x[t - 1] + e[t]
    return x, np.sqrt((1 + phi) / (1 - phi) / (1 - phi * phi) / n)


def ar1_batch(count, n, phi, rng):
    """``count`` AR(1) series of ``n`` samples (as ``ar1``, rows of an
    array), and the exact error of the mean of one at this finite ``n``:

        var(mean) = var/n [(1 + phi)/(1 - phi) - 2 phi (1 - phi^n) / (n (1 - phi)^2)],

    var = 1/(1 - phi^2)."""
    from scipy.signal import lfilter

    e = rng.normal(size=(count, n))
    start = e[:, :1] / np.sqrt(1 - phi * phi)
    x = lfilter([1.0], [1.0, -phi], e[:, 1:], axis=1, zi=phi * start)[0]
    x = np.concatenate([start, x], axis=1)
    var = 1.0 / (1 - phi * phi)
    factor = (1 + phi) / (1 - phi) - 2 * phi * (1 - phi ** n) / (n * (1 - phi) ** 2)
    return x, np.sqrt(var * factor / n)


def two_scales(count, n, phi_fast, phi_slow, slow_share, rng):
    """``count`` series of ``n`` samples, each the sum of a fast and a slow
    AR(1) (``ar1_batch``) scaled so that the slow one holds ``slow_share`` of
    the variance; returns the series and the exact error of one's mean (the
    two errors added in quadrature)."""
    fast, e_fast = ar1_batch(count, n, phi_fast, rng)
    slow, e_slow = ar1_batch(count, n, phi_slow, rng)
    a = np.sqrt((1 - slow_share) * (1 - phi_fast ** 2))   # unit total variance
    b = np.sqrt(slow_share * (1 - phi_slow ** 2))
    return a * fast + b * slow, np.hypot(a * e_fast, b * e_slow)


def tau_int_of_ar1(phi):
    """Integrated autocorrelation time (1 + phi) / (2 (1 - phi)) in samples."""
    return (1 + phi) / (2 * (1 - phi))
