"""When the warm-up and the production are over: ``FixedStrain`` (the
schedule's fixed strains) and ``AccuracyRule`` (a warm-up that ends at the
steady state, a production that ends when target errors are reached;
docs/stopping.md). The run loop (``driver._advance``) asks its rule after
every chunk and tells it of every sample.
"""
import numpy as np

from timeseries import equilibration, stopping

from .. import measure

class FixedStrain:
    """When the warm-up and the production are over: after the fixed strains
    of the schedule (``RunSpec.warmup_strain`` and ``strain``).

    The run loop asks this object, after every chunk of steps (every sample
    ends a chunk), when production started and whether it is over, and tells
    it of every sample (``sampled``); it never reads the lengths of the
    phases itself. ``AccuracyRule`` is the other rule: a warm-up that ends at
    a detected steady state and a production that ends when target errors
    are reached (issue #17). ``FixedStrain`` is used whenever neither is
    asked for, so that such runs are exactly what they were before.
    """

    def __init__(self, schedule):
        self.schedule = schedule

    def production_start(self, run):
        """The step at which production started, or None during the warm-up."""
        warmup = self.schedule.warmup_steps
        return warmup if run.step >= warmup else None

    def production_over(self, run):
        """Whether the run is done."""
        return run.step >= self.schedule.total_steps

    def sampled(self, run):
        """A sample was just recorded (nothing to decide)."""

    def production_samples(self, run):
        """The first sample of the production series (all are production)."""
        return 0

    def attributes(self, run):
        """Output attributes of the rule (none: the fixed schedule says it all)."""
        return {}


class AccuracyRule:
    """A warm-up that ends at the steady state and/or a production that ends
    when target errors are reached (``RunSpec.warmup == "auto"``,
    ``RunSpec.targets``; docs/stopping.md).

    With ``warmup = "auto"`` the run is sampled from its start, every
    ``sample_steps``; the warm-up rule (``timeseries.equilibration.WarmupRule``
    on ``warmup_observables``) is asked after every ``check_samples``-th
    sample and at the sample that reaches ``warmup_max_strain``. When it says
    done, the production starts at its cut (``discard`` samples: the samples
    after it are the production series, the ones before it are dropped) and
    the production's own rule is asked at once. With a fixed warm-up,
    sampling starts after it, as with ``FixedStrain``.

    With targets, ``timeseries.stopping.StoppingRule`` is asked, on the
    summary estimates of the production samples (``measure.summarise``),
    after every ``check_samples``-th sample and at the sample that reaches
    ``max_strain``; without targets the production ends after ``samples``
    samples. Strains are whole steps times ``gammadot dt`` (the rules see the
    strain since the start of the run and the production strain), so every
    decision is a function of the samples alone: where a run is stopped,
    chunked or resumed changes nothing.

    The rule's state (``run.rule_state``: the production's first sample,
    the warm-up decision, the end) is saved with every checkpoint.
    """

    def __init__(self, scene, spec, schedule):
        self.scene = scene
        self.spec = spec
        self.schedule = schedule
        self.per_step = scene.gammadot * scene.dt
        self.warmup = None
        if spec.warmup == "auto":
            self.warmup = equilibration.WarmupRule(
                spec.warmup_min_strain, schedule.warmup_steps * self.per_step)
        self.stopping = None
        if spec.targets:
            self.stopping = stopping.StoppingRule(
                spec.targets, spec.min_strain,
                (schedule.samples * schedule.sample_steps) * self.per_step)

    def _state(self, run):
        if not run.rule_state:
            run.rule_state.update(
                first_sample=None if self.warmup is not None else 0,
                warmup=None, over=False, stop=None)
        return run.rule_state

    def production_start(self, run):
        """The step at which production started, or None during the warm-up."""
        first = self._state(run)["first_sample"]
        if first is None:
            return None
        return self.schedule.sample_from + first * self.schedule.sample_steps

    def production_over(self, run):
        """Whether the run is done."""
        return self._state(run)["over"] or run.step >= self.schedule.total_steps

    def production_samples(self, run):
        """The first sample of the production series."""
        return self._state(run)["first_sample"] or 0

    def _due(self, count, last):
        return count % self.schedule.check_samples == 0 or count >= last

    def sampled(self, run):
        """Decide, after the ``count``-th sample, whether the warm-up or the
        production ends here."""
        state = self._state(run)
        count = len(run.strains)
        if state["first_sample"] is None:
            warm_samples = self.schedule.warmup_steps // self.schedule.sample_steps
            if not self._due(count, warm_samples):
                return
            steps = self.schedule.sample_steps * np.arange(1, count + 1)
            decision = self.warmup.decide(
                (self.schedule.sample_from + steps) * self.per_step,
                {name: np.asarray(run.series[name], dtype=np.float64)
                 for name in self.spec.warmup_observables})
            if not decision.done:
                return
            state["first_sample"] = int(decision.discard)
            state["warmup"] = decision.record()
            for name in self.spec.warmup_observables:
                state["warmup"][f"warmup_cut_{name}"] = int(decision.truncations[name])
                state["warmup"][f"warmup_drift_z_{name}"] = float(decision.drift_z[name])
        produced = count - state["first_sample"]
        if self.stopping is None:
            if produced >= self.schedule.samples:
                state.update(over=True, stop={"stop_reason": "fixed strain"})
            return
        if produced < 1 or not self._due(count, state["first_sample"]
                                         + self.schedule.samples):
            return
        series = {name: np.asarray(values[state["first_sample"]:], dtype=np.float64)
                  for name, values in run.series.items()}
        estimates = measure.summarise(series, self.scene, self.spec.measure)
        decision = self.stopping.decide(
            (produced * self.schedule.sample_steps) * self.per_step, produced, estimates)
        if decision.stop:
            state.update(over=True, stop=decision.record())

    def attributes(self, run):
        """Output attributes: the rules, why each phase ended, the errors
        reached against the targets (docs/output.md)."""
        state = self._state(run)
        spec = self.spec
        out = {"warmup_rule": "mser" if self.warmup is not None else "fixed",
               "production_rule": "targets" if self.stopping is not None else "fixed",
               "check_interval": spec.check_interval,
               "check_samples": self.schedule.check_samples}
        if self.warmup is not None:
            out.update(warmup_min_strain=spec.warmup_min_strain,
                       warmup_max_strain=spec.warmup_max_strain,
                       warmup_observables=",".join(spec.warmup_observables))
            out.update(state["warmup"] or {})
        else:
            out.update(warmup_reason="fixed strain", warmup_discarded_samples=0,
                       warmup_discarded_strain=self.schedule.warmup_steps * self.per_step)
        if self.stopping is not None:
            out.update(targets=spec.targets_text(), min_strain=spec.min_strain,
                       max_strain=spec.max_strain)
        out.update(state["stop"] or {"stop_reason": "max steps"})
        # as run (the requested bounds are warmup_max_strain and max_strain)
        start = self.production_start(run)
        out.update(warmup_strain=start * self.per_step,
                   production_strain=(run.step - start) * self.per_step)
        return out


