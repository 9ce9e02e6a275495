"""The reasons to stop before the run is done (``StopRequests``: the end
of a segment, a signal, ``max_wall_time``, ``stop_after_steps``), the
SIGTERM/SIGINT flag of the command line, and the progress report.

Early stop: with ``max_wall_time`` the run stops before a chunk that could
carry it past the limit (using the longest chunk and checkpoint seen so far,
with a safety factor, ``state.Clock.would_pass``), or on SIGTERM/SIGINT when
called from the command line, writes a checkpoint and returns status
``"stopped"``; the command line then exits with ``EXIT_RESUME`` = 75, or 130
after SIGINT (``outcome.py``).
"""
import dataclasses
import math
import signal

class StopFlag:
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


@dataclasses.dataclass(frozen=True)
class StopRequests:
    """The reasons to stop before the run is done: the end of a segment, a
    signal, ``stop_after_steps`` (tests), ``max_wall_time``. Each check
    returns ``(status, reason)``, or None to go on."""

    stop: StopFlag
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
