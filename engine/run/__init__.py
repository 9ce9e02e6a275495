"""The run driver: warm-up, production with sampling, checkpoints, output.

``execute(scene, spec, out, RunOptions(...))`` runs one ``Scene`` as its
``RunSpec`` says and writes the run file ``out`` (docs/output.md); how it is
built is in docs/run-driver.md. The files, each one part:

| file | what it holds |
|---|---|
| ``spec.py`` | ``RunError``, ``RunSpec`` (what a run does), ``Schedule`` (in whole steps) |
| ``rules.py`` | ``FixedStrain``, ``AccuracyRule``: when the warm-up and the production are over |
| ``state.py`` | ``RunState`` (what a checkpoint holds), ``Clock`` (timers, wall-time guard) |
| ``saving.py`` | ``Checkpointer``, ``default_checkpoint_path``, stale temporaries, the lock |
| ``stops.py`` | ``StopRequests`` (segment end, signal, wall time), the signal flag, ``ProgressReport`` |
| ``provenance.py`` | ``initial_from_file``, ``RunIdentity`` (what determines the result) |
| ``outcome.py`` | ``Outcome``, the exit statuses, the run file and its attributes |
| ``driver.py`` | ``execute``, ``RunOptions``, the session (``_execute``) and its loop (``_advance``) |

Tests: ``tests/test_run.py`` (output contents and round trip, split run
equals continuous run bit for bit, refused checkpoints, power balance),
``tests/test_cli_run.py`` (command line, SIGKILL and resume),
``tests/test_accuracy_run.py``, ``tests/test_segments.py``.
"""
from .driver import RunOptions, execute
from .outcome import EXIT_INTERRUPTED, EXIT_RESUME, EXIT_UNSTABLE, EXIT_USAGE, Outcome
from .provenance import initial_from_file
from .rules import AccuracyRule, FixedStrain
from .saving import default_checkpoint_path
from .spec import CHECK_INTERVAL, WARMUP_OBSERVABLES, RunError, RunSpec, Schedule

__all__ = ["execute", "RunOptions", "RunSpec", "Schedule", "RunError", "Outcome",
           "EXIT_RESUME", "EXIT_USAGE", "EXIT_INTERRUPTED", "EXIT_UNSTABLE",
           "default_checkpoint_path", "initial_from_file", "FixedStrain",
           "AccuracyRule", "CHECK_INTERVAL", "WARMUP_OBSERVABLES"]
