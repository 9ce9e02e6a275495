"""Saving a run in progress: when and where its checkpoints are written
(``Checkpointer``; the atomic write is ``engine.checkpoint.save``), the
temporaries a killed writer left, and the lock that keeps two processes
from running the same output.

Checkpoints are written every ``checkpoint_every_seconds`` of wall time
and/or every ``checkpoint_every_strain`` of strain (at whole multiples of
that strain from the start of the run), and when the run stops early. A run
that finds a checkpoint of itself resumes from it; the continuation is bit
for bit the same as an uninterrupted run (same thread count or not: the
engine's and the measurements' sums do not depend on it). A killed run loses
at most one interval of work. After the run file is written the checkpoint
is deleted. An exclusive ``flock`` on ``.<out>.lock`` (released by the
kernel even after SIGKILL) keeps two processes from running the same output.
"""
import datetime
import time
from pathlib import Path

import numba

from .. import checkpoint as ckpt
from .spec import RunError

def default_checkpoint_path(out):
    """``<out>.checkpoint.npz``, where a run keeps its checkpoint unless told."""
    out = Path(out)
    return out.with_name(out.name + ".checkpoint.npz")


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


def lock_output(out):
    """An exclusive lock on ``.<out>.lock`` next to the output, so that two
    processes never run (and checkpoint) the same run at once; released by
    the operating system when the process dies, even by SIGKILL."""
    import fcntl

    if not out.parent.is_dir():
        return None  # reported by driver._check_request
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


def remove_stale_temporaries(checkpoint, out):
    """Remove the temporary files of a writer killed mid-write (their names
    carry its pid)."""
    for stale in list(checkpoint.parent.glob(f".{checkpoint.name}.tmp*")) \
            + list(folder_of(out).glob(f".{out.name}.tmp*")):
        try:
            stale.unlink()
        except OSError:
            pass


def folder_of(out):
    """The folder of the run file ``out`` (``.`` for a bare name)."""
    return out.parent if str(out.parent) else Path(".")
