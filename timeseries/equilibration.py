"""Where the steady state starts: MSER truncation of a warm-up (pure numpy).

A sheared packing started from a prepared state relaxes towards its steady
state; the samples of that transient bias every time average. The warm-up is
the part of the series to discard.

**MSER** (Marginal Standard Error Rule; White, Simulation 69, 323 (1997);
White, Cobb & Spratt, Proc. Winter Simulation Conf. 2000, 755): truncating the
first ``d`` of ``n`` values ``Y_1..Y_n`` leaves ``k = n - d`` values with mean
``Ybar_d``, and

    MSER(d) = 1/k^2  sum_{i > d} (Y_i - Ybar_d)^2

is (up to a factor ``(k - 1)/k``) the squared naive standard error of the
mean of what is kept. Cutting a biased start lowers the spread faster than
the shrinking ``k`` raises it; once the bias is below the noise, cutting
more only raises it. The truncation is ``d* = argmin MSER(d)``.

**MSER-m** applies the rule to the means of consecutive batches of ``m``
samples (``m = 5``, MSER-5: Spratt 1998; Franklin & White, Proc. Winter
Simulation Conf. 2008), which smooths the noise the statistic
otherwise chases; the truncation in samples is ``m d*``. Batches start at the
first sample; the incomplete last batch is left out.

**Bounded truncation.** A truncation that removes most of the series leaves
too little to average, and near the end ``MSER`` follows a handful of values.
The truncation may remove at most ``max_fraction`` of the batches (one half
by default, as White and later studies advise: Franklin & White 2008; Hoad,
Robinson & Davies, J. Oper. Res. Soc. 61, 1389 (2010)). The minimum is
sought over every ``d`` that keeps at least a tenth of the batches (and at
least ``MSER_MIN_KEPT``: over fewer, ``MSER`` is noise); a minimum beyond
``max_fraction`` means the series has not reached its steady state within
the part that may be discarded (``steady`` is ``False``; a drift, for
instance), and it must go on longer. Seeking the minimum beyond the bound too,
rather than only up to it, keeps a drift whose minimum falls just short of
the bound by noise from passing as steady.

**A drift test of what is kept.** MSER sees a transient only when it moves
the series by more than a few noise standard deviations of the batch means
within the series: a linear drift ``D`` over ``n`` batches of noise ``s``
gives ``MSER(d) ~ D^2 k / (12 n^2) + s^2 / k``, smallest at ``k = sqrt(12) s
n / D``, which lies in the first half (looks steady) whenever ``D < 2
sqrt(12) s ~ 7 s``. A run loop that checks early, while a slow transient has
moved by less than that, would end its warm-up inside it. So what MSER keeps
must also pass **Geweke's test** (Geweke, in Bayesian Statistics 4, 169
(1992)): the mean of its first tenth and of its last half agree,

    z = (mean_first - mean_last) / sqrt(err_first^2 + err_last^2),   |z| <= z_max.

Under the hypothesis tested (no drift) the error of the mean of ``L``
samples is ``err sqrt(n / L)``, ``err`` the blocking error of the mean of all
``n`` kept samples (``timeseries.errors``), which is far better determined
than the blocking error of a tenth of the series; the two segments are 40 %
of the series apart and taken as independent. The errors of the means shrink
as the series grows, so a residual bias that MSER's batch noise hides is
caught. A series too short for a reliable blocking error (the flag of
``timeseries.errors``) fails the test: a series only a few correlation times
long cannot tell a slow transient from noise, whatever the method.

``WarmupRule`` turns this into the decision of a run loop that samples every
few steps: given the strain and the series so far, has the warm-up ended
(``steady``: MSER's minimum within the bound and the drift test passed),
must it end anyway (``max strain``, everything so far then discarded), or go
on? With several observables the truncation is the latest of theirs, and the
warm-up is steady only if all of them are. Everything is deterministic: the
same series give the same decision.

Tests: ``tests/test_stopping.py`` (a transient of known relaxation on AR(1)
noise, a stationary series, a trend, a drift MSER alone cannot see; pymbar's
``detect_equilibration`` as an optional cross-check).
"""
import dataclasses

import numpy as np

from .errors import mean_error

#: Batch length of MSER-5.
MSER_BATCH = 5
#: Fraction of the batches the truncation may remove (White 1997: one half).
MSER_MAX_FRACTION = 0.5
#: Fewest batches MSER is evaluated on (below it, the warm-up goes on).
MSER_MIN_BATCHES = 20
#: The minimum is not sought in the last tenth of the batches, nor where
#: fewer than this many batches would be kept.
MSER_TAIL_FRACTION = 0.1
MSER_MIN_KEPT = 5
#: Geweke's segments (the first tenth and the last half) and the largest |z|
#: of a series without drift.
GEWEKE_FIRST = 0.1
GEWEKE_LAST = 0.5
GEWEKE_Z_MAX = 2.0


@dataclasses.dataclass(frozen=True)
class Truncation:
    """Result of ``mser``: discard ``index`` samples (``batches`` batches, at
    the minimum of ``statistic``); ``steady`` is False when that is beyond
    ``bound`` batches (the index is then no truncation to use)."""
    index: int
    batches: int
    bound: int
    steady: bool
    statistic: np.ndarray = dataclasses.field(repr=False, compare=False)


def batch_means(x, batch_size):
    """Means of consecutive batches of ``batch_size`` samples from the start
    (the incomplete last batch is left out)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError("MSER needs a 1-d series")
    batch_size = int(batch_size)
    if batch_size < 1:
        raise ValueError(f"batch size must be at least 1, got {batch_size}")
    count = x.shape[0] // batch_size
    return x[:count * batch_size].reshape(count, batch_size).mean(axis=1)


def mser_statistic(y):
    """``MSER(d)`` for every ``d = 0 .. len(y) - 1`` (module docstring)."""
    y = np.asarray(y, dtype=np.float64)
    n = y.shape[0]
    if n == 0:
        return np.zeros(0)
    centred = y - y.mean()  # fewer digits lost in the sums of squares
    kept = np.arange(n, 0, -1, dtype=np.float64)  # k = n - d
    sums = np.cumsum(centred[::-1])[::-1]
    squares = np.cumsum((centred * centred)[::-1])[::-1]
    spread = np.maximum(squares - sums * sums / kept, 0.0)
    return spread / (kept * kept)


def mser(x, batch_size=MSER_BATCH, max_fraction=MSER_MAX_FRACTION,
         min_batches=MSER_MIN_BATCHES):
    """MSER-``batch_size`` truncation of the series ``x`` (module docstring).

    Returns a ``Truncation``; with fewer than ``min_batches`` batches it is
    ``index = 0, steady = False`` (too short to tell).
    """
    if not 0.0 < max_fraction < 1.0:
        raise ValueError(f"max_fraction must lie in (0, 1), got {max_fraction}")
    y = batch_means(x, batch_size)
    count = y.shape[0]
    if count < max(int(min_batches), 2):
        return Truncation(0, 0, 0, False, np.zeros(0))
    bound = int(np.floor(max_fraction * count))
    kept = max(MSER_MIN_KEPT, int(np.ceil(MSER_TAIL_FRACTION * count)))
    statistic = mser_statistic(y)[:max(count - kept, bound) + 1]
    best = int(np.argmin(statistic))  # the first minimum on ties
    return Truncation(best * int(batch_size), best, bound, best <= bound, statistic)


def geweke_z(x, first=GEWEKE_FIRST, last=GEWEKE_LAST):
    """Geweke's z of the series ``x`` (module docstring): the difference of
    the means of its first ``first`` and last ``last`` fractions over its
    error if ``x`` has no drift. NaN when a segment has fewer than two
    samples or the blocking error of ``x`` is not reliable."""
    x = np.asarray(x, dtype=np.float64)
    if not (0.0 < first < 1.0 and 0.0 < last < 1.0 and first + last <= 1.0):
        raise ValueError(f"Geweke's segments need 0 < first, last and first + last <= 1, "
                         f"got {first} and {last}")
    n = x.shape[0]
    head, tail = x[:int(first * n)], x[n - int(last * n):]
    if head.shape[0] < 2 or tail.shape[0] < 2:
        return np.nan
    _, error, _, reliable = mean_error(x)
    if not reliable:
        return np.nan
    difference = head.mean() - tail.mean()
    scale = error * np.sqrt(n / head.shape[0] + n / tail.shape[0])
    if scale == 0.0:
        return 0.0 if difference == 0.0 else np.copysign(np.inf, difference)
    return float(difference / scale)


@dataclasses.dataclass(frozen=True)
class WarmupDecision:
    """What ``WarmupRule.decide`` says.

    ``done``: the warm-up has ended; ``reason``: ``"steady"``, ``"max strain"``
    (not steady by then), ``"below min strain"`` or ``"not steady"``;
    ``discard``: samples to discard when done (the production starts at
    sample ``discard``); ``discarded_strain``: strain of the last discarded
    sample (0 when none is); ``truncations``: each observable's MSER
    truncation in samples; ``drift_z``: each observable's Geweke z of what
    its truncation keeps (NaN where MSER found no steady state);
    ``unsteady``: the observables not yet steady.
    """
    done: bool
    reason: str
    discard: int
    discarded_strain: float
    truncations: dict
    drift_z: dict
    unsteady: tuple

    def record(self):
        """JSON-able summary for a run file's attributes."""
        return {"warmup_reason": self.reason, "warmup_discarded_samples": int(self.discard),
                "warmup_discarded_strain": float(self.discarded_strain)}


@dataclasses.dataclass(frozen=True)
class WarmupRule:
    """A warm-up that ends at the steady state, between two strains.

    ``min_strain``: the warm-up discards at least the samples up to this
    strain; ``max_strain``: at this strain the warm-up ends even if not
    steady (everything so far is then discarded, as a fixed warm-up of
    ``max_strain`` would); ``batch_size``, ``max_fraction``, ``min_batches``:
    those of ``mser``; ``z_max``: the bound of the drift test.
    """
    min_strain: float
    max_strain: float
    batch_size: int = MSER_BATCH
    max_fraction: float = MSER_MAX_FRACTION
    min_batches: int = MSER_MIN_BATCHES
    z_max: float = GEWEKE_Z_MAX

    def __post_init__(self):
        if not (np.isfinite(self.min_strain) and np.isfinite(self.max_strain)
                and 0.0 <= self.min_strain <= self.max_strain):
            raise ValueError("warm-up strains need 0 <= min_strain <= max_strain, got "
                             f"{self.min_strain} and {self.max_strain}")
        if int(self.batch_size) < 1 or int(self.min_batches) < 2:
            raise ValueError("MSER needs batch_size >= 1 and min_batches >= 2")
        if not 0.0 < self.max_fraction < 1.0:
            raise ValueError(f"max_fraction must lie in (0, 1), got {self.max_fraction}")
        if not (np.isfinite(self.z_max) and self.z_max > 0.0):
            raise ValueError(f"z_max must be a positive number, got {self.z_max}")

    def decide(self, strain, series):
        """Decision on the warm-up so far.

        ``strain``: the strain of each sample since the start of the run
        (increasing); ``series``: ``{observable: samples}``, each as long as
        ``strain``.
        """
        strain = np.asarray(strain, dtype=np.float64)
        n = strain.shape[0]
        if not series:
            raise ValueError("the warm-up rule needs at least one series")
        for name, x in series.items():
            if np.shape(x) != (n,):
                raise ValueError(f"series {name!r} has shape {np.shape(x)}, "
                                 f"the strain has {n} samples")
        now = float(strain[-1]) if n else 0.0
        # Samples at or below min_strain are always discarded.
        floor = int(np.searchsorted(strain, self.min_strain, side="right"))
        truncations, drift_z, unsteady = {}, {}, []
        for name, x in series.items():
            x = np.asarray(x, dtype=np.float64)
            cut = mser(x[floor:], self.batch_size, self.max_fraction, self.min_batches)
            truncations[name] = floor + cut.index
            drift_z[name] = geweke_z(x[floor + cut.index:]) if cut.steady else np.nan
            # NaN compares False: no z, no steady state.
            if not abs(drift_z[name]) <= self.z_max:
                unsteady.append(name)
        discard = max(truncations.values())

        def strain_of(count):
            return float(strain[count - 1]) if count > 0 else 0.0

        found = truncations, drift_z, tuple(unsteady)
        if now >= self.max_strain and unsteady:
            return WarmupDecision(True, "max strain", n, strain_of(n), *found)
        if now < self.min_strain:
            return WarmupDecision(False, "below min strain", floor, strain_of(floor), *found)
        if unsteady:
            return WarmupDecision(False, "not steady", discard, strain_of(discard), *found)
        return WarmupDecision(True, "steady", discard, strain_of(discard), *found)
