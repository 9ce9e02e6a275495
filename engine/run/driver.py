"""The driver: ``execute`` runs one scene as its ``RunSpec`` says and writes
the run file; ``RunOptions`` says how (checkpoint, restart, initial state,
segment, stops, threads, reports). One session, top to bottom, is
``_execute``; the loop over the parts is ``_advance`` (docs/run-driver.md).

The steps are advanced in chunks (up to the next sample, checkpoint, or
about half a second of work); chunking does not change the trajectory, and
measuring does not change it either (``engine.measure`` works on a copy of
the contact warm starts), so a run measuring fewer groups follows exactly
the same trajectory, only faster. Every kernel the loop calls is compiled
(or loaded from numba's cache) before it, on a copy of the state
(``_compile_kernels``), so that the stepping and sampling times count no
compilation.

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
"""
import dataclasses
import os
from pathlib import Path
from typing import Callable

import numba

from .. import measure
from ..scene import Scene
from ..system import InstabilityError, System
from .outcome import conclude_early, write_run_file
from .provenance import run_identity
from .rules import AccuracyRule, FixedStrain
from .saving import (Checkpointer, default_checkpoint_path, folder_of, lock_output,
                     remove_stale_temporaries)
from .spec import RunError, RunSpec, Schedule
from .state import Clock, RunState
from .stops import ProgressReport, StopFlag, StopRequests


@dataclasses.dataclass(frozen=True)
class RunOptions:
    """How ``execute`` runs a spec: none of these changes the result, except
    where the initial state comes from (``init_from``, ``initial_state``),
    which the run's identity records.

    Attributes:
        checkpoint: the checkpoint's path (None: ``<out>.checkpoint.npz``).
        restart: ignore (and replace) an existing checkpoint and run file.
        init_from: a run file whose final configuration starts this run
            (``provenance.initial_from_file``).
        initial_state: a state dict for ``System(scene, state)`` to start
            from instead of ``System.create(scene)`` (recorded by its
            SHA-256); not with ``init_from``.
        resume_from: a checkpoint of this same run (e.g. the previous
            segment's output) to start from when ``checkpoint`` does not
            exist yet.
        segment_end: end at this step of the schedule (``0 <= segment_end <
            total steps``) and write the state there, as a checkpoint, to
            ``out`` (status ``"segment"``), or the finished state where
            accuracy rules end the run sooner.
        max_wall_time: seconds of this session after which to stop with a
            checkpoint (None: no limit).
        stop_after_steps: stop (with a checkpoint) once this many steps of
            the run are done (tests of the resume).
        threads: numba threads (None: as set).
        handle_signals: stop with a checkpoint on SIGTERM/SIGINT (the
            command line).
        progress: callable ``(phase, step, total_steps, strain_done,
            strain_total, particle_steps_per_second, seconds_left)``, called
            once before the first step with phase ``"start"`` (``"resume"``
            when going on from a checkpoint; speed and time left NaN), then
            after every chunk of steps with ``"warm-up"`` or
            ``"production"`` (None: no report).
        log: callable for one-line notes (resume, checkpoint, stop).
    """

    checkpoint: Path = None
    restart: bool = False
    init_from: Path = None
    initial_state: dict = None
    resume_from: Path = None
    segment_end: int = None
    max_wall_time: float = None
    stop_after_steps: int = None
    threads: int = None
    handle_signals: bool = False
    progress: Callable = None
    log: Callable = None


def execute(scene, spec, out, options=RunOptions()):
    """Run ``scene`` as ``spec`` says, writing the run file ``out``, as
    ``options`` (a ``RunOptions``) say. Returns an ``Outcome``.

    Raises ``RunError``, ``checkpoint.CheckpointError``,
    ``output.OutputError`` or ``SceneError`` with one-line messages.
    """
    if not isinstance(options, RunOptions):
        raise TypeError("execute needs RunOptions")
    stop = StopFlag()
    if options.handle_signals:
        stop.install()
    lock = lock_output(Path(out))
    try:
        return _execute(scene, spec, Path(out), options, stop)
    finally:
        if lock is not None:
            lock.close()
        if options.handle_signals:
            stop.restore()


def _execute(scene, spec, out, options, stop):
    """``execute`` once the lock is held: check the request, choose the
    starting state, compile, run the loop, conclude (docs/run-driver.md)."""
    clock = Clock()
    log = options.log or (lambda message: None)
    schedule = _check_request(scene, spec, out, options)
    identity, init_state = run_identity(scene, spec, options.init_from,
                                        options.initial_state)
    checkpointer = Checkpointer(
        Path(options.checkpoint) if options.checkpoint is not None
        else default_checkpoint_path(out),
        identity, spec.checkpoint_every_seconds, schedule.checkpoint_steps)
    run = _starting_state(scene, spec, schedule, checkpointer, init_state, options, log)
    remove_stale_temporaries(checkpointer.path, out)
    sampler = measure.Sampler(scene, spec.measure)
    rule = FixedStrain(schedule) if spec.fixed_strains \
        else AccuracyRule(scene, spec, schedule)
    clock.end_preparation()
    report = ProgressReport(options.progress, scene, schedule)
    report.start(run)
    if not rule.production_over(run):
        clock.compile(lambda: _compile_kernels(run.system, spec.measure))
    stops = StopRequests(stop, options.max_wall_time, options.stop_after_steps,
                         options.segment_end)
    status, reason = _advance(run, rule, sampler, clock, checkpointer, stops, report)
    if status == "complete" and options.segment_end is not None:
        # An accuracy rule ended the run inside this segment: the segment's
        # file holds the finished state, which the later segments and the
        # run file's job resume and pass on (module docstring, "Segments").
        status, reason = "segment", "the run is over: its accuracy rules ended it"
    if status == "complete":
        return write_run_file(run, rule, scene, spec, clock, checkpointer, out)
    return conclude_early(status, reason, run, clock, checkpointer, out, log)


def _compile_kernels(system, groups):
    """Compile, or load from numba's cache, every kernel the loop will call
    (a step, a neighbour rebuild, a sample of ``groups``), on a copy of
    ``system`` (``System.compile_kernels``): ``system`` is left as it is,
    so the trajectory keeps its bits."""
    try:
        copy = system.compile_kernels()
    except InstabilityError:
        return  # the run's own first chunk reports it, at its own step
    measure.Sampler(system.scene, groups).sample(copy)


def _advance(run, rule, sampler, clock, checkpointer, stops, report):
    """The run loop: advance in chunks of steps, each ending at the next
    event or after about ``CHUNK_SECONDS``; take a sample where one is due,
    report progress, checkpoint when due; until ``rule`` says the production
    is over (``"complete"``) or a stop is asked for. Returns ``(status,
    reason)``."""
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


def _check_request(scene, spec, out, options):
    """The schedule of a run that can start as asked, else ``RunError`` (one
    line); sets the thread count."""
    threads, max_wall_time = options.threads, options.max_wall_time
    segment_end = options.segment_end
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
    folder = folder_of(out)
    if not folder.is_dir():
        raise RunError(f"cannot write {out}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise RunError(f"cannot write {out}: folder {folder} is not writable")
    if out.exists() and not options.restart:
        raise RunError(f"{out} already exists: the run is complete (use --restart to "
                       f"run it again)")
    return schedule


def _starting_state(scene, spec, schedule, checkpointer, init_state, options, log):
    """The ``RunState`` this session starts from: the run's own checkpoint
    (an earlier try), else ``resume_from`` (the previous segment), else the
    initial state (``restart`` removes the checkpoint first)."""
    names = measure.series_names(scene, spec.measure)
    restart, resume_from = options.restart, options.resume_from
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
