"""The run driver: warm-up, production with sampling, checkpoints, output.

A run is fully determined by a ``Scene`` (the physics, ``engine.scene``), a
``RunSpec`` (what to do with it: warm-up strain, production strain, sampling
interval in strain, measured groups) and its initial state (a fresh random
start from the scene's seed, or the final configuration of an earlier run,
``init_from``). How often to checkpoint and when to stop for a wall-time limit
do not change the result.

Schedule, in whole time steps of strain ``dgamma = gammadot dt`` each:

    warm-up      W = ceil(warmup_strain / dgamma) steps (discarded)
    sampling     every S = max(1, round(sample_interval / dgamma)) steps
    production   P = n S steps, n = ceil(strain / (S dgamma)) samples,
                 taken at steps W + S, W + 2 S, ..., W + n S

Accuracy rules (``RunSpec.warmup = "auto"``, ``RunSpec.targets``;
``AccuracyRule``, docs/stopping.md): with an automatic warm-up the run is
sampled from step 0 (at S, 2 S, ...), W is the longest warm-up (``warmup_max_strain``
rounded up to a sample) and the production starts at the steady state's cut,
its series being the samples after it; with targets, n is the most
production samples (``max_strain``) and the production ends at the first
check (every ``check_interval`` of strain, in whole samples) where every
target error is reached, after ``min_strain``. The schedule's total is then
the longest run; the run file records the phases as run.

The steps are advanced in chunks (up to the next sample, checkpoint, or
about half a second of work); chunking does not change the trajectory, and
measuring does not change it either (``engine.measure`` works on a copy of
the contact warm starts), so a run measuring fewer groups follows exactly
the same trajectory, only faster.

Checkpoints (``engine.checkpoint``) are written atomically every
``checkpoint_every_seconds`` of wall time and/or every
``checkpoint_every_strain`` of strain (at whole multiples of that strain
from the start of the run), and when the run stops early. A run that finds a
checkpoint of itself resumes from it; the continuation is bit for bit the
same as an uninterrupted run (same thread count or not: the engine's and the
measurements' sums do not depend on it). A killed run loses at most one
interval of work. After the output file is written the checkpoint is
deleted. An exclusive ``flock`` on ``.<out>.lock`` (released by the kernel
even after SIGKILL) keeps two processes from running the same output.

Segments: a run too long for one cluster job is split into segments run one
after another. A segment (``segment_end``) stops at a fixed step of the
schedule and writes its state there, as a checkpoint, to its output file
instead of the run file; the next segment starts from that file
(``resume_from``), and the last one writes the run file. Where the run is cut
changes nothing in the result (same as any resume; tests/test_segments.py).
With accuracy rules the segments cut the longest run the schedule allows; a
run that ends (its targets reached) inside segment k writes its finished
state as segment k's file, and the segments after it and the last job only
pass that state on: each resumes it, finds the run over, and writes it out
again (the last one as the run file).

Early stop: with ``max_wall_time`` the run stops before a chunk that could
carry it past the limit (using the longest chunk and checkpoint seen so far,
with a safety factor), or on SIGTERM/SIGINT when called from the command line,
writes a checkpoint and returns status ``"stopped"``; the command line then
exits with ``EXIT_RESUME`` = 75 (EX_TEMPFAIL of sysexits.h, "try again":
run the same command again to resume), or 130 after SIGINT.

Starting from another run (``init_from``): the final positions, orientations
and Lees–Edwards offset of the earlier run are kept, and its velocities are
rescaled to the new shear rate: ``v = s (v_old - gammadot_old y x) +
gammadot y x`` and ``w = s w_old`` with ``s = gammadot / gammadot_old``
(steady-state velocities of a quasistatic flow are proportional to the shear
rate; ``s = 1`` keeps them exactly). ``N``, ``alpha`` and ``phi`` must match.
The provenance (file, its SHA-256, its shear rate, code version and end
strain) is recorded in the output.

The output file (``engine.output``) holds the summary values with errors,
the time series, the final configuration, and as global attributes every
scene parameter, the run specification, the schedule, ``code_version``,
``numba_version``, ``wall_time`` (seconds, all sessions), ``steps``,
``particle_steps_per_second`` (``N`` times steps over the time spent
stepping and sampling), ``cpu_time`` (process CPU seconds of the whole run,
all threads and sessions) and ``stepping_cpu_time`` (CPU seconds spent
stepping: the cost of the time steps alone, without preparation and
sampling), ``start_strain``, ``end_strain``, ``resumed`` and ``resumes``.

The driver is made of parts (docs/run-driver.md): ``RunState`` (the system,
schedule, step, series and counters: what a checkpoint holds), ``Clock``
(the timers and the wall-time guard), ``Checkpointer`` (when and where to
save), ``StopRequests`` (segment end, signal, wall time), ``ProgressReport``
and ``FixedStrain``, the rule that says when production starts and when it
is over (the place for accuracy-driven stopping); samples are taken by
``measure.Sampler``. ``_advance`` is the loop over them.

Tests: ``tests/test_run.py`` (output contents and round trip, split run
equals continuous run bit for bit, refused checkpoints, power balance) and
``tests/test_cli_run.py`` (command line, SIGKILL and resume).
"""
import dataclasses
import datetime
import hashlib
import json
import math
import os
import platform
import signal
import sys
import time
from pathlib import Path

import numba
import numpy as np

from timeseries import equilibration, stopping

from . import checkpoint as ckpt
from . import measure, output
from .scene import Scene
from .system import System

#: Exit status: the run stopped early with a checkpoint; run it again.
EXIT_RESUME = 75
#: Exit status: bad input, unreadable file, refused checkpoint.
EXIT_USAGE = 2
#: Exit status after SIGINT (a checkpoint was written).
EXIT_INTERRUPTED = 130
#: Exit status: the run stopped with a numerical instability (dt too large).
EXIT_UNSTABLE = 3

#: Warm-up rules (``RunSpec.warmup``).
WARMUP_RULES = ("fixed", "auto")
#: Series whose steady state ends an automatic warm-up, by default.
WARMUP_OBSERVABLES = ("p", "sigma")
#: Strain between checks of the accuracy rules, by default.
CHECK_INTERVAL = 0.1

#: Wall time a chunk of steps aims at (progress, wall-time checks).
CHUNK_SECONDS = 0.5
#: Safety factor on the predicted time of the next chunk and checkpoint.
STOP_SAFETY = 2.0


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


@dataclasses.dataclass
class Outcome:
    """What ``execute`` returns: ``status`` is ``"complete"``,
    ``"stopped"`` (a checkpoint was left; run again to resume) or
    ``"segment"`` (the state at ``segment_end`` was written to ``out``)."""

    status: str
    out: Path
    checkpoint: Path
    system: System
    series: dict
    strain: np.ndarray
    summary: dict
    attrs: dict
    reason: str = ""


def default_checkpoint_path(out):
    out = Path(out)
    return out.with_name(out.name + ".checkpoint.npz")


def _json_round_trip(document):
    return json.loads(json.dumps(document))


def _file_sha256(path):
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def initial_from_file(scene, path):
    """State and provenance for a run of ``scene`` started from the final
    configuration of the run file ``path`` (module docstring)."""
    attrs, state = output.read_final_state(path)
    for name in ("N", "alpha", "phi"):
        theirs = attrs.get(name)
        ours = getattr(scene, name)
        try:
            same = theirs is not None and float(theirs) == float(ours)
        except (TypeError, ValueError):
            same = False
        if not same:
            raise RunError(f"--init-from {path}: its {name} = {theirs} differs from "
                           f"this scene's {name} = {ours} (N, alpha and phi must match)")
    expected = {"pos": (scene.N, 3), "vel": (scene.N, 3), "omega": (scene.N, 3),
                "quat": (scene.N, 4)}
    for name, shape in expected.items():
        if state[name].shape != shape:
            raise RunError(f"--init-from {path}: final_{name} has shape "
                           f"{state[name].shape}, expected {shape}")
    try:
        old_rate = float(attrs.get("gammadot", scene.gammadot))
    except (TypeError, ValueError):
        old_rate = math.nan
    if not (0.0 <= old_rate < math.inf):
        raise RunError(f"--init-from {path}: its gammadot = {attrs.get('gammadot')!r} "
                       f"is not a shear rate")
    scale = scene.gammadot / old_rate if old_rate > 0 else 1.0
    vel = state["vel"]
    omega = state["omega"]
    if scale != 1.0:
        y = state["pos"][:, 1]
        vel = vel.copy()
        vel[:, 0] -= old_rate * y
        vel *= scale
        vel[:, 0] += scene.gammadot * y
        omega = omega * scale
    new_state = {"pos": state["pos"], "vel": vel, "omega": omega, "quat": state["quat"],
                 "offset": state["offset"], "step": 0, "strain_start": state["strain"]}
    if not scene.is_sphere and not np.any(state["quat"]):
        raise RunError(f"--init-from {path}: it holds no orientations (a sphere run?)")
    sha = _file_sha256(path)
    provenance = {"init_from": str(Path(path).resolve()), "init_from_sha256": sha,
                  "init_from_gammadot": old_rate,
                  "init_from_end_strain": state["strain"],
                  "init_from_code_version": str(attrs.get("code_version", "")),
                  "init_velocity_scale": scale}
    return new_state, {"kind": "file", "sha256": sha}, provenance


class _StopFlag:
    """Set by SIGTERM/SIGINT while a run is in progress (command line)."""

    def __init__(self):
        self.signal = None
        self._previous = {}

    def install(self):
        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                self._previous[sig] = signal.signal(sig, self._handle)
            except (ValueError, OSError):  # not the main thread
                pass

    def restore(self):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}

    def _handle(self, signum, frame):
        self.signal = signum
        # a second signal acts as usual
        signal.signal(signum, self._previous.get(signum, signal.SIG_DFL))


def execute(scene, spec, out, checkpoint=None, restart=False, init_from=None,
            max_wall_time=None, progress=None, log=None, handle_signals=False,
            stop_after_steps=None, threads=None, initial_state=None,
            resume_from=None, segment_end=None):
    """Run ``scene`` as ``spec`` says, writing the run file ``out``.

    ``checkpoint``: checkpoint path (default ``<out>.checkpoint.npz``);
    ``restart``: ignore (and replace) an existing checkpoint and output;
    ``init_from``: run file whose final configuration starts this run;
    ``max_wall_time``: seconds after which to stop with a checkpoint;
    ``progress``: callable ``(phase, step, total_steps, strain_done,
    strain_total, particle_steps_per_second, seconds_left)``, called once
    before the first step with phase ``"start"`` (``"resume"`` when going on
    from a checkpoint; speed and time left NaN), then after every chunk of
    steps with ``"warm-up"`` or ``"production"``;
    ``log``: callable for one-line notes (resume, checkpoint, stop);
    ``stop_after_steps``: stop (with a checkpoint) once this many steps of the
    run are done (for tests of the resume); ``initial_state``: a state dict
    for ``System(scene, state)`` to start from instead of
    ``System.create(scene)`` (recorded by its SHA-256); ``resume_from``: a
    checkpoint of this same run (e.g. the previous segment's output) to start
    from when ``checkpoint`` does not exist yet; ``segment_end``: end at this
    step of the schedule (``0 <= segment_end < total steps``) and write the
    state there, as a checkpoint, to ``out`` (status ``"segment"``; module
    docstring), or the finished state where accuracy rules end the run
    sooner. Returns an ``Outcome``.

    Raises ``RunError``, ``checkpoint.CheckpointError``,
    ``output.OutputError`` or ``SceneError`` with one-line messages.
    """
    stop = _StopFlag()
    if handle_signals:
        stop.install()
    lock = _lock(Path(out))
    try:
        return _execute(scene, spec, out, checkpoint, restart, init_from, max_wall_time,
                        progress, log, stop, stop_after_steps, threads, initial_state,
                        resume_from, segment_end)
    finally:
        if lock is not None:
            lock.close()
        if handle_signals:
            stop.restore()


def _lock(out):
    """An exclusive lock on ``.<out>.lock`` next to the output, so that two
    processes never run (and checkpoint) the same run at once; released by
    the operating system when the process dies, even by SIGKILL."""
    import fcntl

    if not out.parent.is_dir():
        return None  # reported by _check_request
    path = out.with_name(f".{out.name}.lock")
    try:
        handle = open(path, "a")
    except OSError:
        return None  # unwritable folder: reported by _check_request
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        raise RunError(f"another process is running {out} (lock {path})") from None
    return handle


def _execute(scene, spec, out, checkpoint, restart, init_from, max_wall_time, progress,
             log, stop, stop_after_steps, threads, initial_state, resume_from,
             segment_end):
    """``execute`` once the lock is held: check the request, choose the
    starting state, run the loop, conclude (module docstring)."""
    clock = Clock()
    out = Path(out)
    log = log or (lambda message: None)
    schedule = _check_request(scene, spec, out, restart, threads, max_wall_time,
                              segment_end)
    identity, init_state = _identity(scene, spec, init_from, initial_state)
    checkpointer = Checkpointer(
        Path(checkpoint) if checkpoint is not None else default_checkpoint_path(out),
        identity, spec.checkpoint_every_seconds, schedule.checkpoint_steps)
    run = _starting_state(scene, spec, schedule, checkpointer, init_state, restart,
                          resume_from, log)
    _remove_stale_temporaries(checkpointer.path, out)
    sampler = measure.Sampler(scene, spec.measure)
    clock.end_preparation()
    stops = StopRequests(stop, max_wall_time, stop_after_steps, segment_end)
    rule = FixedStrain(schedule) if spec.fixed_strains \
        else AccuracyRule(scene, spec, schedule)
    status, reason = _advance(run, rule, sampler, clock, checkpointer, stops,
                              ProgressReport(progress, scene, schedule))
    if status == "complete" and segment_end is not None:
        # An accuracy rule ended the run inside this segment: the segment's
        # file holds the finished state, which the later segments and the
        # run file's job resume and pass on (module docstring, "Segments").
        status, reason = "segment", "the run is over: its accuracy rules ended it"
    if status == "complete":
        return _write_run_file(run, rule, scene, spec, clock, checkpointer, out)
    return _conclude_early(status, reason, run, clock, checkpointer, out, log)


def _advance(run, rule, sampler, clock, checkpointer, stops, report):
    """The run loop: advance in chunks of steps, each ending at the next
    event or after about ``CHUNK_SECONDS``; take a sample where one is due,
    report progress, checkpoint when due; until ``rule`` says the production
    is over (``"complete"``) or a stop is asked for. Returns ``(status,
    reason)``."""
    report.start(run)
    while not rule.production_over(run):
        stopped = stops.before_chunk(run.step)
        if stopped is None:
            target = clock.chunk_end(run.step, run.next_event(stops.first_stop))
            stopped = stops.out_of_time(clock, target - run.step)
        if stopped is not None:
            return stopped
        clock.advance(run.system, target - run.step)
        run.step = target
        if run.schedule.sample_due(run.step):
            clock.sample(sampler, run, rule)
        start = rule.production_start(run)
        report.chunk_done(run, clock, warming_up=start is None or run.step <= start)
        if not rule.production_over(run) and checkpointer.due(run.step, clock):
            checkpointer.save(run, clock)
    return "complete", ""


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


#: Cost counters summed over the sessions of a run (checkpoint ``meta``,
#: output attributes); ``resumes`` counts the sessions after the first.
COUNTERS = ("wall_time", "stepping_time", "sampling_time", "preparation_time",
            "resumes", "cpu_time", "stepping_cpu_time")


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

    Measures stepping (wall and CPU), sampling and preparation separately,
    so that the output's speed and cost attributes count the time steps
    alone; the longest chunk and checkpoint so far predict whether the next
    chunk fits in ``max_wall_time``. ``totals`` adds this session to the
    counters of the earlier ones."""

    def __init__(self):
        self.session_start = time.perf_counter()
        self.session_cpu_start = time.process_time()
        self.preparation_time = 0.0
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
        total["stepping_time"] += self.stepping_time
        total["sampling_time"] += self.sampling_time
        total["wall_time"] += now - self.session_start
        total["stepping_cpu_time"] += self.stepping_cpu_time
        total["cpu_time"] += time.process_time() - self.session_cpu_start
        return total


@dataclasses.dataclass(frozen=True)
class RunIdentity:
    """What determines a run's result, as its checkpoints record and check
    it: the scene, the specification and where the initial state came from
    (``init``; JSON-able dicts), their SHA-256 ``hash``, and the provenance
    the output carries."""

    scene: dict
    spec: dict
    init: dict
    provenance: dict
    hash: str


def _identity(scene, spec, init_from, initial_state):
    """``(RunIdentity, initial state dict or None for a fresh start)``."""
    scene_dict = _json_round_trip(scene.as_dict())
    spec_dict = _json_round_trip(spec.identity())
    if init_from is not None and initial_state is not None:
        raise RunError("run: give init_from or initial_state, not both")
    if init_from is not None:
        init_state, init_dict, provenance = initial_from_file(scene, init_from)
    elif initial_state is not None:
        init_state = dict(initial_state)
        sha = ckpt.identity_hash({name: hashlib.sha256(
            np.ascontiguousarray(np.asarray(value, dtype=np.float64)).tobytes()
        ).hexdigest() for name, value in init_state.items()})
        init_dict = {"kind": "state", "sha256": sha}
        provenance = {"init_from": "", "initial_state_sha256": sha}
    else:
        init_state, init_dict, provenance = None, {"kind": "fresh"}, {"init_from": ""}
    digest = ckpt.identity_hash({"scene": scene_dict, "spec": spec_dict,
                                 "init": init_dict})
    return RunIdentity(scene_dict, spec_dict, init_dict, provenance, digest), init_state


class Checkpointer:
    """When and where a run saves its ``RunState``: every ``every_seconds``
    of wall time and at whole multiples of ``every_steps`` (0: never), to
    ``path``; the atomic write is ``engine.checkpoint.save``."""

    def __init__(self, path, identity, every_seconds, every_steps):
        self.path = path
        self.identity = identity
        self.every_seconds = every_seconds
        self.every_steps = every_steps

    def due(self, step, clock):
        """Whether a checkpoint is due after ``step``."""
        return bool(self.every_steps and step % self.every_steps == 0) \
            or clock.since_checkpoint() >= self.every_seconds

    def save(self, run, clock, path=None):
        """Write ``run`` to ``path`` (default: the checkpoint path)."""
        begin = time.perf_counter()
        identity = self.identity
        meta = {"identity": identity.hash, "scene": identity.scene,
                "spec": identity.spec, "init": identity.init,
                "provenance": identity.provenance,
                "code_version": ckpt.code_version(), "source_hash": ckpt.source_hash(),
                "numba_version": numba.__version__, "run_step": run.step,
                "counters": clock.totals(run.counters, begin),
                **({"rule_state": run.rule_state} if run.rule_state else {}),
                "written": datetime.datetime.now(datetime.timezone.utc).isoformat()}
        ckpt.save(path or self.path, run.system.state(), run.stacked(), meta)
        clock.checkpoint_written(begin)

    def discard(self):
        """Remove the checkpoint (the run is complete, or was a segment)."""
        if self.path.exists():
            self.path.unlink()


@dataclasses.dataclass(frozen=True)
class StopRequests:
    """The reasons to stop before the run is done: the end of a segment, a
    signal, ``stop_after_steps`` (tests), ``max_wall_time``. Each check
    returns ``(status, reason)``, or None to go on."""

    stop: _StopFlag
    max_wall_time: float = None
    stop_after_steps: int = None
    segment_end: int = None

    @property
    def first_stop(self):
        """The first step at which a stop is asked for (None: none)."""
        stops = [s for s in (self.stop_after_steps, self.segment_end) if s is not None]
        return min(stops) if stops else None

    def before_chunk(self, step):
        """A stop asked for at ``step``: segment end, signal, test stop."""
        if self.segment_end is not None and step >= self.segment_end:
            return "segment", f"segment end at step {self.segment_end}"
        if self.stop.signal is not None:
            return "stopped", f"signal {signal.Signals(self.stop.signal).name}"
        if self.stop_after_steps is not None and step >= self.stop_after_steps:
            return "stopped", f"stop_after_steps = {self.stop_after_steps}"
        return None

    def out_of_time(self, clock, steps):
        """A stop because the next ``steps`` could pass ``max_wall_time``."""
        if self.max_wall_time is not None and clock.would_pass(self.max_wall_time, steps):
            return "stopped", f"max_wall_time = {self.max_wall_time:g} s"
        return None


class ProgressReport:
    """Calls the ``progress`` callable of ``execute`` (None: reports
    nothing): once before the first step, then after every chunk."""

    def __init__(self, progress, scene, schedule):
        self.progress = progress
        self.scene = scene
        self.total = schedule.total_steps

    def _strain(self, step):
        return step * self.scene.gammadot * self.scene.dt

    def start(self, run):
        if self.progress is not None:
            self.progress("resume" if run.counters["resumes"] else "start", run.step,
                          self.total, self._strain(run.step), self._strain(self.total),
                          math.nan, math.nan)

    def chunk_done(self, run, clock, warming_up):
        if self.progress is None:
            return
        speed = clock.speed
        left = (self.total - run.step) / speed if speed else math.nan
        self.progress("warm-up" if warming_up else "production", run.step, self.total,
                      self._strain(run.step), self._strain(self.total),
                      self.scene.N * speed if speed else math.nan, left)


def _check_request(scene, spec, out, restart, threads, max_wall_time, segment_end):
    """The schedule of a run that can start as asked, else ``RunError`` (one
    line); sets the thread count."""
    if not isinstance(scene, Scene):
        raise TypeError("execute needs a Scene")
    if not isinstance(spec, RunSpec):
        raise TypeError("execute needs a RunSpec")
    if threads is not None:
        if not 1 <= int(threads) <= numba.config.NUMBA_NUM_THREADS:
            raise RunError(f"run: threads = {threads} must lie in [1, "
                           f"{numba.config.NUMBA_NUM_THREADS}] (NUMBA_NUM_THREADS)")
        numba.set_num_threads(int(threads))
    schedule = Schedule.of(scene, spec)
    if max_wall_time is not None and not (max_wall_time > 0):
        raise RunError(f"run: max_wall_time = {max_wall_time} must be > 0")
    if scene.is_sphere and any(t.name == "W" for t in spec.targets):
        raise RunError("run: target 'W' is not defined for spheres (alpha = 1)")
    if segment_end is not None and not 0 <= segment_end < schedule.total_steps:
        raise RunError(f"run: segment_end = {segment_end} must lie in [0, "
                       f"{schedule.total_steps}) (the run's steps)")
    folder = _folder(out)
    if not folder.is_dir():
        raise RunError(f"cannot write {out}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise RunError(f"cannot write {out}: folder {folder} is not writable")
    if out.exists() and not restart:
        raise RunError(f"{out} already exists: the run is complete (use --restart to "
                       f"run it again)")
    return schedule


def _folder(out):
    return out.parent if str(out.parent) else Path(".")


def _starting_state(scene, spec, schedule, checkpointer, init_state, restart, resume_from,
                    log):
    """The ``RunState`` this session starts from: the run's own checkpoint
    (an earlier try), else ``resume_from`` (the previous segment), else the
    initial state (``restart`` removes the checkpoint first)."""
    names = measure.series_names(scene, spec.measure)
    source = None
    if not restart:
        if checkpointer.path.exists():
            source = checkpointer.path
        elif resume_from is not None:
            source = Path(resume_from)
    if source is None:
        if restart:
            checkpointer.discard()
        system = System(scene, init_state) if init_state is not None \
            else System.create(scene)
        return RunState.fresh(system, schedule, names)
    run = RunState.resume(source, scene, schedule, names, checkpointer.identity)
    log(f"resuming from {source} at strain {run.system.strain:.6g} "
        f"(step {run.step} of {schedule.total_steps})")
    return run


def _remove_stale_temporaries(checkpoint, out):
    """Remove the temporary files of a writer killed mid-write (their names
    carry its pid)."""
    for stale in list(checkpoint.parent.glob(f".{checkpoint.name}.tmp*")) \
            + list(_folder(out).glob(f".{out.name}.tmp*")):
        try:
            stale.unlink()
        except OSError:
            pass


def _conclude_early(status, reason, run, clock, checkpointer, out, log):
    """Save the state of a run that stops before its end: a segment's to
    ``out`` (and the working checkpoint goes), a stopped run's to its
    checkpoint."""
    where = f"at strain {run.system.strain:.6g}, step {run.step} of " \
            f"{run.schedule.total_steps}"
    if status == "segment":
        checkpointer.save(run, clock, path=out)
        checkpointer.discard()
        log(f"segment done {where} ({reason}): state written to {out} (continue "
            f"with --resume-from {out})")
    else:
        checkpointer.save(run, clock)
        log(f"stopped ({reason}) {where}; checkpoint {checkpointer.path}: run again "
            f"to resume")
    series = run.stacked()
    strain = series.pop("strain")
    return Outcome(status, out, checkpointer.path, run.system, series, strain, {}, {},
                   reason)


def _write_run_file(run, rule, scene, spec, clock, checkpointer, out):
    """Summarise a complete run (its production samples), write its run
    file, remove the checkpoint."""
    first = rule.production_samples(run)
    series = {name: values[first:] for name, values in run.stacked().items()}
    strain = series.pop("strain")
    summary = measure.summarise(series, scene, spec.measure)
    counters = clock.totals(run.counters, time.perf_counter())
    loop_time = counters["stepping_time"] + counters["sampling_time"]
    attrs = _attributes(scene, spec, run, rule.production_start(run), len(strain),
                        counters, checkpointer.identity.provenance, loop_time)
    attrs.update(rule.attributes(run))
    summary_meta = {name: measure.SUMMARY[name][1:] for name in summary}
    series_meta = {name: measure.SERIES[name][2:4] for name in run.names}
    system = run.system
    final = {"pos": system.pos, "vel": system.vel, "omega": system.omega,
             "quat": system.quat, "offset": system.offset, "strain": system.strain}
    output.write_dataset(out, output.build_dataset(summary, summary_meta, series,
                                                   series_meta, strain, final, attrs))
    checkpointer.discard()
    return Outcome("complete", out, checkpointer.path, system, series, strain, summary,
                   attrs)


def _attributes(scene, spec, run, production_start, samples, counters, provenance,
                loop_time):
    """The global attributes of a complete run: its phases as run (a fixed
    schedule's, or where the accuracy rules ended them), cost, provenance."""
    schedule, steps, start_strain = run.schedule, run.step, run.start_strain
    attrs = {"title": "shearjam run: sheared bidisperse spheroids",
             "Conventions": "CF-1.8",
             "units_note": "lengths in d_s, energies in k_e, masses in m_s, times in "
                           "t0 = d_s sqrt(m_s/k_e)"}
    attrs.update(scene.as_dict())
    attrs.update({
        "box_length": scene.box_length, "volume": scene.box_length ** 3,
        "warmup_strain": spec.warmup_strain, "production_strain": spec.strain,
        "sample_interval": spec.sample_interval, "measure": ",".join(spec.measure),
        "checkpoint_every_seconds": spec.checkpoint_every_seconds,
        "checkpoint_every_strain": spec.checkpoint_every_strain,
        "warmup_steps": production_start, "sample_steps": schedule.sample_steps,
        "samples": samples, "production_steps": steps - production_start,
        "steps": steps,
        "start_strain": start_strain,
        "production_start_strain": start_strain
        + production_start * scene.gammadot * scene.dt,
        "end_strain": run.system.strain,
        "code_version": ckpt.code_version(), "source_hash": ckpt.source_hash(),
        "numba_version": numba.__version__, "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "threads": numba.get_num_threads(),
        "wall_time": counters["wall_time"],
        "preparation_time": counters["preparation_time"],
        "stepping_time": counters["stepping_time"],
        "sampling_time": counters["sampling_time"],
        "cpu_time": counters["cpu_time"],
        "stepping_cpu_time": counters["stepping_cpu_time"],
        "particle_steps_per_second": scene.N * steps / loop_time if loop_time > 0
        else math.nan,
        "resumed": int(counters["resumes"] > 0), "resumes": counters["resumes"],
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(
            timespec="seconds"),
        "command": " ".join(sys.argv) if sys.argv else "",
    })
    attrs.update(provenance)
    return attrs
