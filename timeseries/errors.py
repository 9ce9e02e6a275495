"""Statistical errors of time averages of correlated samples (pure numpy).

Successive samples of a sheared packing are correlated, so the naive error
``std(x) / sqrt(n)`` is too small. Two standard tools are used here:

**Blocking** (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)). The
series is averaged over blocks of ``B = 1, 2, 4, ...`` consecutive samples;
the naive error of the mean of the block averages,

    s_B = sqrt( var(block means) / (n_B - 1) ),     n_B = n // B blocks,

grows with ``B`` and levels off once blocks are longer than the correlation
time. Its own uncertainty is ``s_B / sqrt(2 (n_B - 1))``.

**Choice of the block length.** ``optimal_block_size`` takes the smallest
``B`` (from the blocking levels) that satisfies the criterion of Lee, Conduit,
Nemec, López Ríos & Drummond (Phys. Rev. E 83, 066706 (2011); the criterion
pyblock uses), ``B^3 > 2 n (s_B / s_1)^4``:
``(s_B/s_1)^2`` is the estimated integrated autocorrelation time in samples,
and the criterion makes the block long enough that the bias from correlations
between blocks is smaller than the statistical error of ``s_B``. If no level
satisfies it, the series is too short for a reliable error; the largest level
with at least ``MIN_BLOCKS`` blocks is used and ``reliable`` is ``False``.

**Functions of several averages** (ratios such as ``v / w``, fractions such as
``T / (T + X + R)``, square roots) get their error by the **jackknife over
blocks**: with ``n_B`` blocks of the chosen length, the estimate ``f`` is
recomputed from the averages of all data but block ``k``, and

    err(f) = sqrt( (n_B - 1) / n_B  sum_k (f_k - mean_k f_k)^2 ).

For ``f`` = the mean of one series this equals the batch-means error of the
block means exactly; for a nonlinear ``f`` it is the propagation of errors
with the covariances of all series included (for instance the strong
correlation between the power input and the dissipation). The block length of
a combined estimate is the largest of the optimal block lengths of the series
it uses. The value reported is always ``f`` of the averages over all samples.
When ``n`` is not a multiple of the block length, the blocks are taken from
the end of the series (the earliest samples, closest to the discarded
transient, are left out of the error estimate only).

Tests: ``tests/test_statistics.py`` (AR(1) processes with a known
correlation time; the jackknife equals batch means for a linear estimate).
"""
import numpy as np

#: Fewest blocks an error estimate is allowed to rest on.
MIN_BLOCKS = 8


def blocking_levels(x):
    """Blocking analysis of a 1-d series.

    Returns ``(block_sizes, errors, error_errors)`` as arrays, one entry per
    level ``B = 1, 2, 4, ...`` with at least two blocks.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError("blocking needs a 1-d series")
    sizes, errors, error_errors = [], [], []
    size = 1
    while x.shape[0] // size >= 2:
        count = x.shape[0] // size
        means = x[x.shape[0] - count * size:].reshape(count, size).mean(axis=1)
        error = np.sqrt(np.var(means, ddof=1) / count)
        sizes.append(size)
        errors.append(error)
        error_errors.append(error / np.sqrt(2.0 * (count - 1)))
        size *= 2
    return np.array(sizes, dtype=np.int64), np.array(errors), np.array(error_errors)


def optimal_block_size(x):
    """Block length for the error of the mean of ``x`` (module docstring).

    Returns ``(block_size, reliable)``. A constant series gives ``(1, True)``.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[0]
    if n < 2:
        return 1, False
    sizes, errors, _ = blocking_levels(x)
    if errors[0] == 0.0 or not np.isfinite(errors[0]):
        return 1, bool(np.isfinite(errors[0]))
    ratio4 = (errors / errors[0]) ** 4
    usable = n // sizes >= MIN_BLOCKS
    for size, r4, ok in zip(sizes, ratio4, usable):
        if ok and size ** 3 > 2.0 * n * r4:
            return int(size), True
    candidates = sizes[usable]
    if candidates.shape[0] == 0:
        return 1, False
    return int(candidates[-1]), False


def jackknife(function, series, block_size):
    """Value and jackknife-over-blocks error of ``function(*means)``.

    ``series`` is a sequence of 1-d arrays of equal length (one per argument
    of ``function``); ``function`` takes their means (scalars) and returns a
    scalar. Returns ``(value, error)``; the error is NaN with fewer than two
    blocks.
    """
    arrays = [np.asarray(s, dtype=np.float64) for s in series]
    n = arrays[0].shape[0]
    if any(a.shape != (n,) for a in arrays):
        raise ValueError("jackknife needs 1-d series of equal length")
    if n == 0:
        return np.nan, np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        value = float(function(*[a.mean() for a in arrays]))
        block_size = max(1, int(block_size))
        count = n // block_size
        if count < 2:
            return value, np.nan
        start = n - count * block_size
        block_sums = [a[start:].reshape(count, block_size).sum(axis=1) for a in arrays]
        totals = [s.sum() for s in block_sums]
        used = (count - 1) * block_size
        leave_out = np.array([
            function(*[(total - sums[k]) / used for total, sums in zip(totals, block_sums)])
            for k in range(count)], dtype=np.float64)
        error = float(np.sqrt((count - 1) / count
                              * np.sum((leave_out - leave_out.mean()) ** 2)))
    return value, error


def estimate(function, series):
    """``function`` of the means of ``series`` with its error (module
    docstring): the block length is the largest optimal block length of the
    series. Returns ``(value, error, block_size, reliable)``."""
    block_size, reliable = 1, True
    for s in series:
        size, ok = optimal_block_size(s)
        block_size = max(block_size, size)
        reliable = reliable and ok
    value, error = jackknife(function, series, block_size)
    return value, error, block_size, reliable


def mean_error(x):
    """Mean of ``x`` and its error. Returns ``(mean, error, block_size,
    reliable)``."""
    return estimate(lambda m: m, [x])
