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

    Only the first four determine the result (``identity``).
    """

    warmup_strain: float = 1.0
    strain: float = 2.0
    sample_interval: float = 1e-3
    measure: tuple = measure.GROUPS
    checkpoint_every_seconds: float = 600.0
    checkpoint_every_strain: float = math.inf

    def __post_init__(self):
        for name in ("warmup_strain", "strain", "sample_interval",
                     "checkpoint_every_seconds", "checkpoint_every_strain"):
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

    def identity(self):
        """The fields that determine the result (JSON-able)."""
        return {"warmup_strain": self.warmup_strain, "strain": self.strain,
                "sample_interval": self.sample_interval, "measure": list(self.measure)}


@dataclasses.dataclass(frozen=True)
class Schedule:
    """Whole-step schedule of a run (module docstring)."""

    warmup_steps: int
    sample_steps: int
    samples: int
    checkpoint_steps: int  # 0: no strain checkpoints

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
        warmup = int(math.ceil(spec.warmup_strain / per_step - 1e-9)) \
            if spec.warmup_strain > 0 else 0
        sample = max(1, int(round(spec.sample_interval / per_step)))
        samples = max(1, int(math.ceil(spec.strain / (sample * per_step) - 1e-9)))
        every = 0
        if math.isfinite(spec.checkpoint_every_strain):
            every = max(1, int(round(spec.checkpoint_every_strain / per_step)))
        return cls(warmup, sample, samples, every)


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
    docstring). Returns an ``Outcome``.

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
        return None  # reported by _execute
    path = out.with_name(f".{out.name}.lock")
    try:
        handle = open(path, "a")
    except OSError:
        return None  # unwritable folder: reported by _execute
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        raise RunError(f"another process is running {out} (lock {path})") from None
    return handle


def _execute(scene, spec, out, checkpoint, restart, init_from, max_wall_time, progress,
             log, stop, stop_after_steps, threads, initial_state, resume_from,
             segment_end):
    session_start = time.perf_counter()
    session_cpu_start = time.process_time()
    if not isinstance(scene, Scene):
        raise TypeError("execute needs a Scene")
    if not isinstance(spec, RunSpec):
        raise TypeError("execute needs a RunSpec")
    if threads is not None:
        if not 1 <= int(threads) <= numba.config.NUMBA_NUM_THREADS:
            raise RunError(f"run: threads = {threads} must lie in [1, "
                           f"{numba.config.NUMBA_NUM_THREADS}] (NUMBA_NUM_THREADS)")
        numba.set_num_threads(int(threads))
    log = log or (lambda message: None)
    out = Path(out)
    checkpoint = Path(checkpoint) if checkpoint is not None else default_checkpoint_path(out)
    schedule = Schedule.of(scene, spec)
    if max_wall_time is not None and not (max_wall_time > 0):
        raise RunError(f"run: max_wall_time = {max_wall_time} must be > 0")
    if segment_end is not None and not 0 <= segment_end < schedule.total_steps:
        raise RunError(f"run: segment_end = {segment_end} must lie in [0, "
                       f"{schedule.total_steps}) (the run's steps)")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise RunError(f"cannot write {out}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise RunError(f"cannot write {out}: folder {folder} is not writable")
    if out.exists() and not restart:
        raise RunError(f"{out} already exists: the run is complete (use --restart to "
                       f"run it again)")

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
    identity = ckpt.identity_hash({"scene": scene_dict, "spec": spec_dict,
                                   "init": init_dict})

    names = measure.series_names(scene, spec.measure)
    series = {name: [] for name in names}
    strains = []
    step = 0
    previous = {"wall_time": 0.0, "stepping_time": 0.0, "sampling_time": 0.0,
                "preparation_time": 0.0, "resumes": 0, "cpu_time": 0.0,
                "stepping_cpu_time": 0.0}
    system = None
    source = None  # what to resume from: an earlier try's checkpoint, else resume_from
    if not restart:
        if checkpoint.exists():
            source = checkpoint
        elif resume_from is not None:
            source = Path(resume_from)
    if source is not None:
        state, saved, meta = ckpt.load(source)
        ckpt.check(source, meta, scene_dict, spec_dict, init_dict)
        try:
            system = System(scene, state)
            step = int(meta["run_step"])
            strains = list(np.asarray(saved["strain"], dtype=np.float64))
            for name in names:
                series[name] = list(np.asarray(saved[name], dtype=np.float64))
            for key in previous:
                previous[key] = meta["counters"][key] if "cpu_time" not in key \
                    else meta["counters"].get(key, math.nan)
        except (KeyError, ValueError, TypeError) as error:
            raise ckpt.CheckpointError(
                f"checkpoint {source} is corrupt (content: "
                f"{' '.join(str(error).split())}); {ckpt.RESTART_HINT}") from None
        if len(strains) != _samples_done(schedule, step) \
                or any(len(series[n]) != len(strains) for n in names):
            raise ckpt.CheckpointError(f"checkpoint {source} is corrupt (series and "
                                       f"step disagree); {ckpt.RESTART_HINT}")
        previous["resumes"] += 1
        log(f"resuming from {source} at strain {system.strain:.6g} "
            f"(step {step} of {schedule.total_steps})")
    else:
        if restart and checkpoint.exists():
            checkpoint.unlink()
        system = System(scene, init_state) if init_state is not None \
            else System.create(scene)
    # temporary files of a writer killed mid-write (their names carry its pid)
    for stale in list(checkpoint.parent.glob(f".{checkpoint.name}.tmp*")) \
            + list(folder.glob(f".{out.name}.tmp*")):
        try:
            stale.unlink()
        except OSError:
            pass
    start_strain = float(system.strain - step * scene.gammadot * scene.dt)
    sampler = measure.Sampler(scene, spec.measure)
    preparation_time = time.perf_counter() - session_start

    counters = dict(previous)
    counters["preparation_time"] += preparation_time
    stepping_time = 0.0
    stepping_cpu_time = 0.0
    sampling_time = 0.0
    last_checkpoint = time.perf_counter()
    longest_chunk = 0.0
    longest_checkpoint = 0.0
    speed = None  # steps per second of stepping
    session_steps = 0
    status, reason = "complete", ""

    def save_checkpoint(path=checkpoint):
        nonlocal last_checkpoint, longest_checkpoint
        begin = time.perf_counter()
        now_counters = dict(counters)
        now_counters["stepping_time"] += stepping_time
        now_counters["sampling_time"] += sampling_time
        now_counters["wall_time"] += begin - session_start
        now_counters["stepping_cpu_time"] += stepping_cpu_time
        now_counters["cpu_time"] += time.process_time() - session_cpu_start
        meta = {"identity": identity, "scene": scene_dict, "spec": spec_dict,
                "init": init_dict, "provenance": provenance,
                "code_version": ckpt.code_version(), "source_hash": ckpt.source_hash(),
                "numba_version": numba.__version__, "run_step": step,
                "counters": now_counters,
                "written": datetime.datetime.now(datetime.timezone.utc).isoformat()}
        ckpt.save(path, system.state(), _stack(series, strains, names), meta)
        last_checkpoint = time.perf_counter()
        longest_checkpoint = max(longest_checkpoint, last_checkpoint - begin)

    if progress is not None:
        progress("resume" if previous["resumes"] else "start", step,
                 schedule.total_steps, step * scene.gammadot * scene.dt,
                 schedule.total_steps * scene.gammadot * scene.dt, math.nan, math.nan)
    stops = [s for s in (stop_after_steps, segment_end) if s is not None]
    first_stop = min(stops) if stops else None
    while step < schedule.total_steps:
        if segment_end is not None and step >= segment_end:
            status, reason = "segment", f"segment end at step {segment_end}"
            break
        if stop.signal is not None:
            status = "stopped"
            reason = f"signal {signal.Signals(stop.signal).name}"
            break
        if stop_after_steps is not None and step >= stop_after_steps:
            status, reason = "stopped", f"stop_after_steps = {stop_after_steps}"
            break
        target = _next_event(schedule, step, first_stop)
        if speed is not None:
            target = min(target, step + max(1, int(CHUNK_SECONDS * speed)))
        else:
            target = min(target, step + 10)
        if max_wall_time is not None:
            elapsed = time.perf_counter() - session_start
            predicted = (target - step) / speed if speed else 0.0
            needed = STOP_SAFETY * (max(predicted, longest_chunk)
                                    + longest_checkpoint) + 0.1
            if elapsed + needed > max_wall_time:
                status = "stopped"
                reason = f"max_wall_time = {max_wall_time:g} s"
                break
        begin = time.perf_counter()
        begin_cpu = time.process_time()
        system.advance_steps(target - step)
        chunk_time = time.perf_counter() - begin
        stepping_cpu_time += time.process_time() - begin_cpu
        stepping_time += chunk_time
        longest_chunk = max(longest_chunk, chunk_time)
        session_steps += target - step
        speed = session_steps / stepping_time if stepping_time > 0 else None
        step = target
        if step > schedule.warmup_steps \
                and (step - schedule.warmup_steps) % schedule.sample_steps == 0:
            begin = time.perf_counter()
            values = sampler.sample(system)
            for name in names:
                series[name].append(values[name])
            strains.append(system.strain)
            sampling_time += time.perf_counter() - begin
        if progress is not None:
            left = (schedule.total_steps - step) / speed if speed else math.nan
            progress("warm-up" if step <= schedule.warmup_steps else "production",
                     step, schedule.total_steps,
                     step * scene.gammadot * scene.dt,
                     schedule.total_steps * scene.gammadot * scene.dt,
                     scene.N * speed if speed else math.nan, left)
        if step < schedule.total_steps and (
                (schedule.checkpoint_steps and step % schedule.checkpoint_steps == 0)
                or time.perf_counter() - last_checkpoint
                >= spec.checkpoint_every_seconds):
            save_checkpoint()

    if status == "stopped":
        save_checkpoint()
    if status == "segment":
        save_checkpoint(out)
        if checkpoint.exists():
            checkpoint.unlink()
    counters["stepping_time"] += stepping_time
    counters["stepping_cpu_time"] += stepping_cpu_time
    counters["sampling_time"] += sampling_time
    stacked = _stack(series, strains, names)
    strain_array = stacked.pop("strain")
    if status == "segment":
        log(f"segment done at strain {system.strain:.6g}, step {step} of "
            f"{schedule.total_steps}: state written to {out} (continue with "
            f"--resume-from {out})")
        return Outcome("segment", out, checkpoint, system, stacked, strain_array, {}, {},
                       reason)
    if status == "stopped":
        log(f"stopped ({reason}) at strain {system.strain:.6g}, step {step} of "
            f"{schedule.total_steps}; checkpoint {checkpoint}: run again to resume")
        return Outcome("stopped", out, checkpoint, system, stacked, strain_array, {}, {},
                       reason)

    summary = measure.summarise(stacked, scene, spec.measure)
    counters["wall_time"] += time.perf_counter() - session_start
    counters["cpu_time"] += time.process_time() - session_cpu_start
    loop_time = counters["stepping_time"] + counters["sampling_time"]
    attrs = _attributes(scene, spec, schedule, counters, provenance, start_strain,
                        system.strain, loop_time)
    summary_meta = {name: measure.SUMMARY[name][1:] for name in summary}
    series_meta = {name: measure.SERIES[name][2:4] for name in names}
    final = {"pos": system.pos, "vel": system.vel, "omega": system.omega,
             "quat": system.quat, "offset": system.offset, "strain": system.strain}
    dataset = output.build_dataset(summary, summary_meta, stacked, series_meta,
                                   strain_array, final, attrs)
    output.write_dataset(out, dataset)
    if checkpoint.exists():
        checkpoint.unlink()
    return Outcome("complete", out, checkpoint, system, stacked, strain_array, summary,
                   attrs)


def _samples_done(schedule, step):
    if step <= schedule.warmup_steps:
        return 0
    return (step - schedule.warmup_steps) // schedule.sample_steps


def _next_event(schedule, step, stop_after_steps):
    """The next step at which something happens: end of warm-up, a sample, a
    strain checkpoint, the end, or a requested stop."""
    events = [schedule.total_steps]
    if step < schedule.warmup_steps:
        events.append(schedule.warmup_steps)
    else:
        done = step - schedule.warmup_steps
        events.append(schedule.warmup_steps
                      + (done // schedule.sample_steps + 1) * schedule.sample_steps)
    if schedule.checkpoint_steps:
        events.append((step // schedule.checkpoint_steps + 1) * schedule.checkpoint_steps)
    if stop_after_steps is not None and stop_after_steps > step:
        events.append(stop_after_steps)
    return min(events)


def _stack(series, strains, names):
    out = {"strain": np.asarray(strains, dtype=np.float64)}
    for name in names:
        values = series[name]
        if values:
            out[name] = np.asarray(values, dtype=np.float64)
        else:
            shape = measure.SERIES[name][1]
            out[name] = np.zeros((0,) + tuple(shape))
    return out


def _attributes(scene, spec, schedule, counters, provenance, start_strain, end_strain,
                loop_time):
    steps = schedule.total_steps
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
        "warmup_steps": schedule.warmup_steps, "sample_steps": schedule.sample_steps,
        "samples": schedule.samples, "production_steps": schedule.production_steps,
        "steps": steps,
        "start_strain": start_strain,
        "production_start_strain": start_strain
        + schedule.warmup_steps * scene.gammadot * scene.dt,
        "end_strain": end_strain,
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
