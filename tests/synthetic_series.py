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
