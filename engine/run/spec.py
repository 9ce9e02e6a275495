"""What a run does: its specification (``RunSpec``) and the whole-step
schedule it comes to (``Schedule``).

A run is fully determined by a ``Scene`` (the physics, ``engine.scene``), a
``RunSpec`` (what to do with it: warm-up strain, production strain, sampling
interval in strain, measured groups, accuracy rules) and its initial state
(``provenance.py``). How often to checkpoint and when to stop for a
wall-time limit do not change the result.

Schedule, in whole time steps of strain ``dgamma = gammadot dt`` each:

    warm-up      W = ceil(warmup_strain / dgamma) steps (discarded)
    sampling     every S = max(1, round(sample_interval / dgamma)) steps
    production   P = n S steps, n = ceil(strain / (S dgamma)) samples,
                 taken at steps W + S, W + 2 S, ..., W + n S

With accuracy rules (``RunSpec.warmup = "auto"``, ``RunSpec.targets``;
``rules.AccuracyRule``, docs/stopping.md) the run is sampled from step 0 (at
S, 2 S, ...) when the warm-up is automatic, W is the longest warm-up
(``warmup_max_strain`` rounded up to a sample), and with targets n is the
most production samples (``max_strain``): the schedule's total is then the
longest run, and the rule decides where the phases end.
"""
import dataclasses
import math

from timeseries import stopping

from .. import measure

#: Warm-up rules (``RunSpec.warmup``).
WARMUP_RULES = ("fixed", "auto")
#: Series whose steady state ends an automatic warm-up, by default.
WARMUP_OBSERVABLES = ("p", "sigma")
#: Strain between checks of the accuracy rules, by default.
CHECK_INTERVAL = 0.1


class RunError(ValueError):
    """A run cannot be started as asked (one-line message)."""


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """What a run does with its scene.

    Attributes:
        warmup_strain: strain run first and discarded (steady state).
        strain: production strain, sampled.
        sample_interval: strain between samples.
        measure: measurement groups (``engine.measure.GROUPS``; default all).
        checkpoint_every_seconds: wall time between checkpoints (inf: none).
        checkpoint_every_strain: strain between checkpoints (inf: none).
        warmup: ``"fixed"`` (``warmup_strain``) or ``"auto"``: the warm-up
            ends at the steady state detected by ``timeseries.equilibration``
            (MSER-5 and Geweke's drift test) on ``warmup_observables``, between
            ``warmup_min_strain`` and ``warmup_max_strain`` (None:
            ``warmup_strain``).
        targets: target errors (``timeseries.stopping.Target`` of summary
            values, ``engine.measure.SUMMARY``); with targets the production
            ends when all are reached (``timeseries.stopping``), between
            ``min_strain`` and ``max_strain`` (None: ``strain``).
        check_interval: strain between two checks of these rules (rounded to
            whole samples).

    All but the checkpoint intervals determine the result (``identity``);
    the fields of the accuracy rules enter it only where they are used, so
    a run with fixed strains has the identity it always had.
    """

    warmup_strain: float = 1.0
    strain: float = 2.0
    sample_interval: float = 1e-3
    measure: tuple = measure.GROUPS
    checkpoint_every_seconds: float = 600.0
    checkpoint_every_strain: float = math.inf
    warmup: str = "fixed"
    warmup_min_strain: float = 0.0
    warmup_max_strain: float = None
    warmup_observables: tuple = WARMUP_OBSERVABLES
    targets: tuple = ()
    min_strain: float = 0.0
    max_strain: float = None
    check_interval: float = CHECK_INTERVAL

    def __post_init__(self):
        if self.warmup_max_strain is None:
            object.__setattr__(self, "warmup_max_strain", self.warmup_strain)
        if self.max_strain is None:
            object.__setattr__(self, "max_strain", self.strain)
        for name in ("warmup_strain", "strain", "sample_interval",
                     "checkpoint_every_seconds", "checkpoint_every_strain",
                     "warmup_min_strain", "warmup_max_strain", "min_strain",
                     "max_strain", "check_interval"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or math.isnan(value):
                raise RunError(f"run: {name} = {value!r} must be a number")
            object.__setattr__(self, name, float(value))
        if not (0.0 <= self.warmup_strain < math.inf):
            raise RunError(f"run: warmup_strain = {self.warmup_strain:g} must be >= 0 "
                           f"and finite")
        if not (0.0 < self.strain < math.inf):
            raise RunError(f"run: strain = {self.strain:g} must be > 0 and finite")
        if not (0.0 < self.sample_interval <= self.strain):
            raise RunError(f"run: sample_interval = {self.sample_interval:g} must lie "
                           f"in (0, strain = {self.strain:g}]")
        for name in ("checkpoint_every_seconds", "checkpoint_every_strain"):
            if not getattr(self, name) > 0.0:
                raise RunError(f"run: {name} = {getattr(self, name):g} must be > 0 "
                               f"(inf for never)")
        try:
            object.__setattr__(self, "measure", measure.normalise_groups(self.measure))
        except ValueError as error:
            raise RunError(f"run: {error}") from None
        self._check_accuracy_rules()

    def _check_accuracy_rules(self):
        if self.warmup not in WARMUP_RULES:
            raise RunError(f"run: warmup = {self.warmup!r} must be one of "
                           f"{', '.join(WARMUP_RULES)}")
        if self.warmup == "auto":
            if not 0.0 <= self.warmup_min_strain <= self.warmup_max_strain < math.inf \
                    or self.warmup_max_strain <= 0.0:
                raise RunError(f"run: the warm-up strains need 0 <= warmup_min_strain = "
                               f"{self.warmup_min_strain:g} <= warmup_max_strain = "
                               f"{self.warmup_max_strain:g}, finite and > 0")
            if self.sample_interval > self.warmup_max_strain:
                raise RunError(f"run: sample_interval = {self.sample_interval:g} must "
                               f"not exceed warmup_max_strain = "
                               f"{self.warmup_max_strain:g} (the warm-up is sampled)")
            names = tuple(self.warmup_observables)
            scalar = [name for name, (group, shape, *_) in measure.SERIES.items()
                      if group in self.measure and shape == ()]
            bad = [name for name in names if name not in scalar]
            if not names or bad:
                raise RunError(f"run: warm-up observable {bad[0] if bad else '(none)'!r} "
                               f"is not a scalar series this run measures: choose from "
                               f"{', '.join(scalar)}")
            object.__setattr__(self, "warmup_observables", names)
        targets = tuple(self.targets)
        object.__setattr__(self, "targets", targets)
        if targets:
            try:
                stopping.StoppingRule(targets, self.min_strain, self.max_strain)
            except ValueError as error:
                raise RunError(f"run: {error}") from None
            known = measure.summary_names(self.measure)
            for target in targets:
                if target.name not in known:
                    raise RunError(f"run: target {target.name!r} is not a summary value "
                                   f"this run measures: choose from {', '.join(known)}")
            if self.sample_interval > self.max_strain:
                raise RunError(f"run: sample_interval = {self.sample_interval:g} must "
                               f"not exceed max_strain = {self.max_strain:g}")
        if not (0.0 < self.check_interval < math.inf):
            raise RunError(f"run: check_interval = {self.check_interval:g} must be > 0 "
                           f"and finite")

    @property
    def fixed_strains(self):
        """Whether both phases have fixed lengths (no accuracy rule)."""
        return self.warmup == "fixed" and not self.targets

    def identity(self):
        """The fields that determine the result (JSON-able)."""
        out = {"warmup_strain": self.warmup_strain, "strain": self.strain,
               "sample_interval": self.sample_interval, "measure": list(self.measure)}
        if self.warmup == "auto":
            out.update(warmup="auto", warmup_min_strain=self.warmup_min_strain,
                       warmup_max_strain=self.warmup_max_strain,
                       warmup_observables=list(self.warmup_observables))
        if self.targets:
            out.update(targets=[[t.name, "error" if t.error is not None else "relative",
                                 t.error if t.error is not None else t.relative]
                                for t in self.targets],
                       min_strain=self.min_strain, max_strain=self.max_strain)
        if not self.fixed_strains:
            out["check_interval"] = self.check_interval
        return out

    def targets_text(self):
        """The targets as ``name=error`` or ``name=percent%``, comma-separated."""
        return ",".join(f"{t.name}={t.error:g}" if t.error is not None
                        else f"{t.name}={100.0 * t.relative:g}%" for t in self.targets)


@dataclasses.dataclass(frozen=True)
class Schedule:
    """Whole-step schedule of a run (module docstring)."""

    warmup_steps: int  # with warmup "auto": the longest warm-up
    sample_steps: int
    samples: int  # with targets: the most production samples
    checkpoint_steps: int  # 0: no strain checkpoints
    sample_from: int = None  # samples at sample_from + k sample_steps, k >= 1
    check_samples: int = 1  # samples between checks of the accuracy rules

    def __post_init__(self):
        if self.sample_from is None:
            object.__setattr__(self, "sample_from", self.warmup_steps)

    def sample_due(self, step):
        """Whether a sample is taken at ``step``."""
        return step > self.sample_from \
            and (step - self.sample_from) % self.sample_steps == 0

    def samples_before(self, step):
        """The number of samples taken up to and including ``step``."""
        return max(0, step - self.sample_from) // self.sample_steps

    @property
    def production_steps(self):
        return self.samples * self.sample_steps

    @property
    def total_steps(self):
        return self.warmup_steps + self.production_steps

    @classmethod
    def of(cls, scene, spec):
        if scene.gammadot <= 0.0:
            raise RunError("run: a run is specified by strain and needs gammadot > 0")
        per_step = scene.gammadot * scene.dt
        sample = max(1, int(round(spec.sample_interval / per_step)))
        every = 0
        if math.isfinite(spec.checkpoint_every_strain):
            every = max(1, int(round(spec.checkpoint_every_strain / per_step)))
        if spec.fixed_strains:
            warmup = int(math.ceil(spec.warmup_strain / per_step - 1e-9)) \
                if spec.warmup_strain > 0 else 0
            samples = max(1, int(math.ceil(spec.strain / (sample * per_step) - 1e-9)))
            return cls(warmup, sample, samples, every)
        check = max(1, int(round(spec.check_interval / (sample * per_step))))
        if spec.warmup == "auto":
            # sampled from the start, the longest warm-up ends on a sample
            warmup = sample * max(1, int(math.ceil(
                spec.warmup_max_strain / (sample * per_step) - 1e-9)))
            sample_from = 0
        else:
            warmup = int(math.ceil(spec.warmup_strain / per_step - 1e-9)) \
                if spec.warmup_strain > 0 else 0
            sample_from = warmup
        production = spec.max_strain if spec.targets else spec.strain
        samples = max(1, int(math.ceil(production / (sample * per_step) - 1e-9)))
        return cls(warmup, sample, samples, every, sample_from, check)

