"""How a session ends: the ``Outcome`` that ``execute`` returns, the exit
statuses of the command line, and the run file of a complete run (summary,
series, final configuration and attributes: docs/output.md), or the state
saved by a run that stops early or ends a segment.

The run file's global attributes are every scene parameter, the run
specification, the phases as run, ``code_version``, ``numba_version``, the
provenance, ``resumed`` and ``resumes``, and its cost, summed over all
sessions: ``wall_time``, ``preparation_time``, ``compile_time`` (compiling
the kernels of the loop, or loading them from numba's cache, before it),
``stepping_time``, ``sampling_time`` (wall seconds), ``cpu_time`` (process
CPU seconds of the whole run, all threads, compilation included),
``stepping_cpu_time`` (CPU seconds of the time steps alone) and
``particle_steps_per_second`` (``N`` times steps over the stepping and
sampling time).
"""
import dataclasses
import datetime
import math
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np

from .. import checkpoint as ckpt
from .. import measure, output
from ..system import System

#: Exit status: the run stopped early with a checkpoint; run it again.
EXIT_RESUME = 75
#: Exit status: bad input, unreadable file, refused checkpoint.
EXIT_USAGE = 2
#: Exit status after SIGINT (a checkpoint was written).
EXIT_INTERRUPTED = 130
#: Exit status: the run stopped with a numerical instability (dt too large).
EXIT_UNSTABLE = 3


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


def conclude_early(status, reason, run, clock, checkpointer, out, log):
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


def write_run_file(run, rule, scene, spec, clock, checkpointer, out):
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
        "compile_time": counters["compile_time"],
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
