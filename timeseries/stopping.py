"""When a production run is accurate enough to stop (pure numpy).

A run is made for some observables (for fig 11c, ``wz_over_gammadot``); it can
stop once their statistical errors reach targets, instead of after a fixed
strain. The rule, checked every few samples by the run loop:

1. below ``min_strain`` of production: go on, whatever the errors say (a
   floor against stopping on a lucky early estimate, and a length the
   figures can count on);
2. every target met: stop, ``"targets reached"``;
3. at or past ``max_strain``: stop, ``"max strain"`` (the errors then are what
   they are, and the record says which targets were missed);
4. otherwise go on.

A target is met when the observable's error, raised by ``margin`` times its
own uncertainty, is at most the target, and the error is **reliable**. The
errors are those of ``timeseries.errors.estimate`` (blocking with the
block-length criterion of Lee, Needs & Drummond, and the jackknife over
blocks for functions of several averages), whose ``reliable`` flag is False
while the series is too short for that criterion: on a short series with long
correlations the blocking error is too small, so an unreliable error never
stops a run. With ``n_B`` blocks the error is itself uncertain by a fraction
``1 / sqrt(2 (n_B - 1))``; the test is

    error * (1 + margin / sqrt(2 (n_B - 1))) <= target.

Without the margin (``margin = 0``) a rule checked often stops at the first
downward fluctuation of the estimate, and the blocking error is biased low
at the block lengths a short series allows, so runs stop early: on AR(1)
series, at a median 0.8 of the length the target needs (docs/stopping.md);
``margin = 1`` (the default) brings the median to that length. A target is
absolute (``error``) or relative to the observable's value (``relative``:
the target is ``relative * |value|``).

The rule is a pure function of the production strain and the estimates, with
no state and no randomness: the same run gives the same decision at the same
sample, so a run that stops on it is reproducible. ``StoppingRule`` keeps the
criteria; ``decide`` takes the estimates a loop has (``engine.measure.summarise``
returns them in that form), ``decide_means`` the series of observables that
are plain time averages.

Tests: ``tests/test_stopping.py`` (AR(1) series of known correlation time: the
strain at which a target is declared reached, against the analytic error of
the mean; the bounds; determinism).
"""
import dataclasses
import math
from collections.abc import Mapping

from .errors import mean_error

#: Sigmas of the error's own uncertainty added before comparing with a target.
ERROR_MARGIN = 1.0

#: Why a decision stops or goes on.
TARGETS_REACHED = "targets reached"
MAX_STRAIN = "max strain"
BELOW_MIN_STRAIN = "below min strain"
TARGETS_NOT_REACHED = "targets not reached"


@dataclasses.dataclass(frozen=True)
class Target:
    """Target error of one observable: ``error`` (absolute, in the
    observable's units) or ``relative`` (a fraction of ``|value|``); exactly
    one of them."""
    name: str
    error: float | None = None
    relative: float | None = None

    def __post_init__(self):
        given = [v for v in (self.error, self.relative) if v is not None]
        if len(given) != 1:
            raise ValueError(f"target of {self.name!r}: give exactly one of an absolute "
                             "error and a relative error")
        if not (math.isfinite(given[0]) and given[0] > 0.0):
            raise ValueError(f"target of {self.name!r}: the error must be a positive "
                             f"number, got {given[0]}")

    def bound(self, value):
        """The error allowed at ``value``."""
        if self.error is not None:
            return float(self.error)
        return float(self.relative) * abs(float(value))


def targets_from_mapping(mapping):
    """Targets from a config mapping ``{observable: spec}``; ``spec`` is a
    number (an absolute error), ``{"error": x}`` or ``{"relative": f}``."""
    if not isinstance(mapping, Mapping) or not mapping:
        raise ValueError("target errors must be a non-empty mapping of observable "
                         "names to errors")
    targets = []
    for name, spec in mapping.items():
        if isinstance(spec, bool):
            raise ValueError(f"target of {name!r}: expected a number or a mapping, got {spec!r}")
        if isinstance(spec, (int, float)):
            targets.append(Target(str(name), error=float(spec)))
        elif isinstance(spec, Mapping) and set(spec) in ({"error"}, {"relative"}):
            key, = spec
            try:
                number = float(spec[key])
            except (TypeError, ValueError):
                raise ValueError(f"target of {name!r}: {key} must be a number, "
                                 f"got {spec[key]!r}") from None
            targets.append(Target(str(name), **{key: number}))
        else:
            raise ValueError(f"target of {name!r}: expected a number, {{error: x}} or "
                             f"{{relative: f}}, got {spec!r}")
    return tuple(targets)


@dataclasses.dataclass(frozen=True)
class Progress:
    """One target at one check: the value, its error, the error raised by
    the margin (``upper``), the error allowed, whether the error is reliable,
    and whether the target is met."""
    value: float
    error: float
    upper: float
    allowed: float
    reliable: bool
    met: bool


@dataclasses.dataclass(frozen=True)
class Decision:
    """``stop``: whether the run stops now; ``reason``: one of
    ``TARGETS_REACHED``, ``MAX_STRAIN``, ``BELOW_MIN_STRAIN``,
    ``TARGETS_NOT_REACHED``; ``strain``: the production strain of the check;
    ``progress``: ``{observable: Progress}``."""
    stop: bool
    reason: str
    strain: float
    progress: dict

    def record(self):
        """JSON-able summary for a run file's attributes."""
        out = {"stop_reason": self.reason, "stop_strain": float(self.strain)}
        for name, p in self.progress.items():
            out[f"{name}_target_error"] = float(p.allowed)
            out[f"{name}_error_achieved"] = float(p.error)
            out[f"{name}_target_met"] = int(p.met)
        return out


def _check_criteria(min_strain, max_strain, margin):
    if not (0.0 <= min_strain <= max_strain and math.isfinite(max_strain)):
        raise ValueError("production strains need 0 <= min_strain <= max_strain, got "
                         f"{min_strain} and {max_strain}")
    if not (math.isfinite(margin) and margin >= 0.0):
        raise ValueError(f"the error margin must be a number >= 0, got {margin}")


def decide(strain, samples, estimates, targets, min_strain, max_strain,
           margin=ERROR_MARGIN):
    """Stop or go on (module docstring).

    ``strain``: production strain so far; ``samples``: the number of
    production samples the estimates come from; ``estimates``: ``{observable:
    (value, error, block_size, reliable)}`` as ``timeseries.errors.estimate``
    returns them (further observables are ignored); ``targets``: a sequence
    of ``Target``; ``min_strain <= max_strain``: the bounds of the
    production; ``margin >= 0``: sigmas of the error's uncertainty.
    """
    strain = float(strain)
    _check_criteria(min_strain, max_strain, margin)
    if not targets:
        raise ValueError("the stopping rule needs at least one target")
    progress = {}
    for target in targets:
        if target.name not in estimates:
            raise ValueError(f"no estimate of {target.name!r}, which has a target error")
        value, error, block_size, reliable = estimates[target.name]
        value, error = float(value), float(error)
        allowed = target.bound(value) if math.isfinite(value) else math.nan
        blocks = int(samples) // max(1, int(block_size))
        upper = (error * (1.0 + margin / math.sqrt(2.0 * (blocks - 1)))
                 if blocks >= 2 else math.nan)
        # NaN errors and allowances compare False: never met.
        met = bool(reliable) and upper <= allowed
        progress[target.name] = Progress(value, error, upper, allowed, bool(reliable), met)
    if strain < min_strain:
        return Decision(False, BELOW_MIN_STRAIN, strain, progress)
    if all(p.met for p in progress.values()):
        return Decision(True, TARGETS_REACHED, strain, progress)
    if strain >= max_strain:
        return Decision(True, MAX_STRAIN, strain, progress)
    return Decision(False, TARGETS_NOT_REACHED, strain, progress)


@dataclasses.dataclass(frozen=True)
class StoppingRule:
    """The criteria of a production phase (``decide``): its ``targets``
    (a sequence of ``Target``, or a mapping for ``targets_from_mapping``) and
    the bounds ``min_strain <= max_strain``, and the ``margin``."""
    targets: tuple
    min_strain: float
    max_strain: float
    margin: float = ERROR_MARGIN

    def __post_init__(self):
        targets = self.targets
        if isinstance(targets, Mapping):
            targets = targets_from_mapping(targets)
        targets = tuple(targets)
        if not targets or not all(isinstance(t, Target) for t in targets):
            raise ValueError("the stopping rule needs a non-empty sequence of targets")
        names = [t.name for t in targets]
        if len(set(names)) != len(names):
            raise ValueError(f"more than one target for one observable: {names}")
        object.__setattr__(self, "targets", targets)
        _check_criteria(self.min_strain, self.max_strain, self.margin)

    @property
    def observables(self):
        return tuple(t.name for t in self.targets)

    def decide(self, strain, samples, estimates):
        """``decide`` with these criteria, on ``{observable: (value, error,
        block_size, reliable)}`` from ``samples`` samples."""
        return decide(strain, samples, estimates, self.targets, self.min_strain,
                      self.max_strain, self.margin)

    def decide_means(self, strain, series):
        """``decide`` for observables that are time averages of one series
        each: ``series`` maps each target's observable to its production
        samples so far."""
        missing = [name for name in self.observables if name not in series]
        if missing:
            raise ValueError(f"no series of {missing[0]!r}, which has a target error")
        lengths = {len(series[name]) for name in self.observables}
        if len(lengths) != 1:
            raise ValueError("the series of the observables differ in length")
        return self.decide(strain, lengths.pop(), {name: mean_error(series[name])
                                                   for name in self.observables})
