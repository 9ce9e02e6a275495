"""Where a run stands (``RunState``: what a checkpoint holds) and the
session's timers (``Clock``: stepping, sampling, preparation, compilation,
and the wall-time guard).
"""
import dataclasses
import math
import time

import numpy as np

from .. import checkpoint as ckpt
from .. import measure
from ..system import System
from .spec import Schedule

#: Wall time a chunk of steps aims at (progress, wall-time checks).
CHUNK_SECONDS = 0.5
#: Safety factor on the predicted time of the next chunk and checkpoint.
STOP_SAFETY = 2.0

#: Cost counters summed over the sessions of a run (checkpoint ``meta``,
#: output attributes); ``resumes`` counts the sessions after the first.
COUNTERS = ("wall_time", "stepping_time", "sampling_time", "preparation_time",
            "compile_time", "resumes", "cpu_time", "stepping_cpu_time")


@dataclasses.dataclass
class RunState:
    """Where a run stands: its system, schedule, step, the series sampled so
    far (``strains``: the strain of each sample) and the cost counters of its
    earlier sessions. A checkpoint saves exactly this (with the run's
    ``RunIdentity``) and ``resume`` restores it."""

    system: System
    schedule: Schedule
    names: list  # the measured series (``measure.series_names``)
    start_strain: float  # strain at step 0 of the run
    step: int = 0
    series: dict = dataclasses.field(default_factory=dict)
    strains: list = dataclasses.field(default_factory=list)
    counters: dict = dataclasses.field(
        default_factory=lambda: {name: 0 if name == "resumes" else 0.0
                                 for name in COUNTERS})
    rule_state: dict = dataclasses.field(default_factory=dict)  # AccuracyRule's

    @classmethod
    def fresh(cls, system, schedule, names):
        """A run at its step 0, nothing sampled yet."""
        return cls(system, schedule, names, float(system.strain),
                   series={name: [] for name in names})

    @classmethod
    def resume(cls, source, scene, schedule, names, identity):
        """The state saved in the checkpoint ``source``, checked against the
        run's identity; ``CheckpointError`` (one line) if it cannot be used."""
        state, saved, meta = ckpt.load(source)
        ckpt.check(source, meta, identity.scene, identity.spec, identity.init)
        try:
            system = System(scene, state)
            step = int(meta["run_step"])
            strains = list(np.asarray(saved["strain"], dtype=np.float64))
            series = {name: list(np.asarray(saved[name], dtype=np.float64))
                      for name in names}
            counters = {key: meta["counters"][key] if "cpu_time" not in key
                        else meta["counters"].get(key, math.nan) for key in COUNTERS}
            rule_state = dict(meta.get("rule_state", {}))
        except (KeyError, ValueError, TypeError) as error:
            raise ckpt.CheckpointError(
                f"checkpoint {source} is corrupt (content: "
                f"{' '.join(str(error).split())}); {ckpt.RESTART_HINT}") from None
        if len(strains) != schedule.samples_before(step) \
                or any(len(series[n]) != len(strains) for n in names):
            raise ckpt.CheckpointError(f"checkpoint {source} is corrupt (series and "
                                       f"step disagree); {ckpt.RESTART_HINT}")
        counters["resumes"] += 1
        start_strain = float(system.strain - step * scene.gammadot * scene.dt)
        return cls(system, schedule, names, start_strain, step, series, strains,
                   counters, rule_state)

    def record(self, values):
        """Append one sample (``Sampler.sample``) taken at the current step."""
        for name in self.names:
            self.series[name].append(values[name])
        self.strains.append(self.system.strain)

    def stacked(self):
        """The series so far as arrays, with ``strain`` first."""
        out = {"strain": np.asarray(self.strains, dtype=np.float64)}
        for name in self.names:
            values = self.series[name]
            if values:
                out[name] = np.asarray(values, dtype=np.float64)
            else:
                out[name] = np.zeros((0,) + tuple(measure.SERIES[name][1]))
        return out

    def next_event(self, requested_stop):
        """The next step at which something happens: end of warm-up, a
        sample, a strain checkpoint, the end, or a requested stop."""
        schedule, step = self.schedule, self.step
        events = [schedule.total_steps]
        if step < schedule.sample_from:
            events.append(schedule.sample_from)
        else:
            done = step - schedule.sample_from
            events.append(schedule.sample_from
                          + (done // schedule.sample_steps + 1) * schedule.sample_steps)
        if schedule.checkpoint_steps:
            events.append((step // schedule.checkpoint_steps + 1)
                          * schedule.checkpoint_steps)
        if requested_stop is not None and requested_stop > step:
            events.append(requested_stop)
        return min(events)


class Clock:
    """The timers of one session and the wall-time guard.

    Measures preparation, compilation, stepping (wall and CPU) and sampling
    separately, so that the output's speed and cost attributes count the
    time steps alone; the longest chunk and checkpoint so far predict
    whether the next chunk fits in ``max_wall_time``. ``totals`` adds this
    session to the counters of the earlier ones."""

    def __init__(self):
        self.session_start = time.perf_counter()
        self.session_cpu_start = time.process_time()
        self.preparation_time = 0.0
        self.compile_time = 0.0
        self.stepping_time = 0.0
        self.stepping_cpu_time = 0.0
        self.sampling_time = 0.0
        self.longest_chunk = 0.0
        self.longest_checkpoint = 0.0
        self.session_steps = 0
        self.last_checkpoint = self.session_start

    def end_preparation(self):
        """The session's preparation (checks, starting state) is over; the
        checkpoint interval counts from here."""
        self.preparation_time = time.perf_counter() - self.session_start
        self.last_checkpoint = time.perf_counter()

    def compile(self, compile_kernels):
        """``compile_kernels()``, timed as this session's compilation: numba
        compiles a kernel (or loads it from its cache) at its first call,
        which would otherwise count as stepping or sampling time (several
        seconds per variant on a cold cache). The checkpoint interval counts
        from its end."""
        begin = time.perf_counter()
        compile_kernels()
        self.last_checkpoint = time.perf_counter()
        self.compile_time = self.last_checkpoint - begin

    @property
    def speed(self):
        """Steps per second of stepping in this session (None before any)."""
        return self.session_steps / self.stepping_time if self.stepping_time > 0 \
            else None

    def chunk_end(self, step, event):
        """The end of the next chunk: ``event``, or earlier so that the chunk
        takes about ``CHUNK_SECONDS`` (10 steps while the speed is unknown)."""
        speed = self.speed
        if speed is not None:
            return min(event, step + max(1, int(CHUNK_SECONDS * speed)))
        return min(event, step + 10)

    def would_pass(self, limit, steps):
        """Whether ``steps`` more steps and a checkpoint could carry this
        session past ``limit`` seconds (with ``STOP_SAFETY``)."""
        elapsed = time.perf_counter() - self.session_start
        speed = self.speed
        predicted = steps / speed if speed else 0.0
        needed = STOP_SAFETY * (max(predicted, self.longest_chunk)
                                + self.longest_checkpoint) + 0.1
        return elapsed + needed > limit

    def advance(self, system, steps):
        """``system.advance_steps(steps)``, timed."""
        begin = time.perf_counter()
        begin_cpu = time.process_time()
        system.advance_steps(steps)
        chunk_time = time.perf_counter() - begin
        self.stepping_cpu_time += time.process_time() - begin_cpu
        self.stepping_time += chunk_time
        self.longest_chunk = max(self.longest_chunk, chunk_time)
        self.session_steps += steps

    def sample(self, sampler, run, rule):
        """Take a sample of ``run.system``, record it and let ``rule``
        decide on it, timed (the checks count as sampling time)."""
        begin = time.perf_counter()
        run.record(sampler.sample(run.system))
        rule.sampled(run)
        self.sampling_time += time.perf_counter() - begin

    def since_checkpoint(self):
        """Seconds since the last checkpoint (or the end of preparation)."""
        return time.perf_counter() - self.last_checkpoint

    def checkpoint_written(self, begin):
        """A checkpoint begun at ``begin`` (``perf_counter``) is written."""
        self.last_checkpoint = time.perf_counter()
        self.longest_checkpoint = max(self.longest_checkpoint,
                                      self.last_checkpoint - begin)

    def totals(self, counters, now):
        """``counters`` of the earlier sessions plus this one up to ``now``
        (a ``perf_counter`` reading; CPU time up to this call)."""
        total = dict(counters)
        total["preparation_time"] += self.preparation_time
        total["compile_time"] += self.compile_time
        total["stepping_time"] += self.stepping_time
        total["sampling_time"] += self.sampling_time
        total["wall_time"] += now - self.session_start
        total["stepping_cpu_time"] += self.stepping_cpu_time
        total["cpu_time"] += time.process_time() - self.session_cpu_start
        return total

