"""Command line of the engine: ``python -m engine {bench,run} ...``.

Every bad input ends in a one-line message on stderr and exit status 2,
never a traceback. ``run`` exits with 0 when the run is complete, 75
(EX_TEMPFAIL, "resume me") when it stopped early for ``--max-wall-time`` or
SIGTERM and left a checkpoint (run the same command again to resume), 130
after SIGINT (also with a checkpoint), 3 when the run stopped with a numerical
instability (the time step is too large), and 1 on an unexpected internal error
(one line; set ``SHEARJAM_TRACEBACK=1`` for the traceback).
With ``--stop-at-fraction``, 0 means that the run's segment is complete.
"""
import argparse
import math
import os
import sys

from .scene import INTEGRATORS, Scene, SceneError


class _OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error message (no usage block)."""

    def error(self, message):
        self.exit(2, f"error: {self.prog}: {message} (see --help)\n")

DEFAULTS = Scene.__dataclass_fields__


def _positive_int(text):
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def _non_negative(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value >= 0.0 or math.isinf(value):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def _add_bench(subparsers):
    p = subparsers.add_parser(
        "bench", help="steady-state speed in particle-steps per second (JSON lines)",
        description="Prints one JSON line per scene with the steady-state speed in "
                    "particle-steps per second: each scene is sheared through a warm-up "
                    "strain first (compilation, preparation and warm-up excluded).")
    p.add_argument("--alpha", type=float, action="append",
                   help="aspect ratio; repeat for several (default: 1.00, 1.02, 2.0)")
    p.add_argument("--N", type=int, default=1024, help="particles (default 1024)")
    p.add_argument("--phi", type=float, default=0.65, help="packing fraction (default 0.65)")
    p.add_argument("--gammadot", type=float, default=1e-4,
                   help="shear rate in 1/t0 (default 1e-4)")
    p.add_argument("--integrator", choices=INTEGRATORS,
                   default=DEFAULTS["integrator"].default,
                   help="time integrator (default %(default)s)")
    p.add_argument("--dt", type=float, default=DEFAULTS["dt"].default,
                   help="time step in t0 (default %(default)s)")
    p.add_argument("--contact-tolerance", type=float,
                   default=DEFAULTS["contact_tolerance"].default,
                   help="contact-solver tolerance on lambda (default %(default)g)")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="numba threads (default: NUMBA_NUM_THREADS or all cores)")
    p.add_argument("--seconds", type=float, default=3.0,
                   help="minimum timed wall time per scene (default 3)")
    p.add_argument("--warmup-strain", type=_non_negative, default=0.5,
                   help="untimed strain before timing, to reach the sheared steady "
                        "state (default 0.5; the relaxed start has far fewer "
                        "contacts)")
    p.add_argument("--warmup-steps", type=int, default=200,
                   help="at least this many untimed steps (default 200)")
    p.add_argument("--seed", type=int, default=1, help="seed of the initial state")
    p.set_defaults(handler=_run_bench)


def _run_bench(args):
    from . import bench
    return bench.main(args)


def _number(text):
    """A float, ``inf`` allowed; NaN refused."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError("NaN is not allowed")
    return value


def _fraction(text):
    """``k/K`` with whole numbers 0 < k < K (a segment's end)."""
    try:
        k, K = (int(part) for part in text.split("/"))
    except ValueError:
        k = K = 0
    if not 0 < k < K:
        raise argparse.ArgumentTypeError(f"must be k/K with whole numbers 0 < k < K, "
                                         f"got {text!r}")
    return k, K


def _integer(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _add_run(subparsers):
    from .measure import GROUPS
    from .run import EXIT_RESUME, EXIT_UNSTABLE, RunSpec

    spec = RunSpec()
    p = subparsers.add_parser(
        "run", help="one run: warm-up, sampled production, netCDF output, checkpoints",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        description="Simulate one scene: warm-up strain (discarded), then a production "
                    "strain sampled every --sample-interval of strain; writes one netCDF "
                    "file (summary values with errors, time series, final configuration) "
                    "when complete. Units: length d_s (small diameter), energy k_e, mass "
                    "m_s, time t0 = d_s sqrt(m_s/k_e); strains are dimensionless. "
                    "A checkpoint (<out>.checkpoint.npz unless --checkpoint) is written "
                    "every --checkpoint-every seconds; running the same command again "
                    "resumes from it.",
        epilog=f"exit status: 0 complete (the run, or its segment); 2 bad input, "
               f"unreadable file or refused checkpoint; {EXIT_UNSTABLE} numerical instability (dt too large); "
               f"{EXIT_RESUME} stopped early by --max-wall-time or SIGTERM "
               f"with a checkpoint (run the same command again to resume); 130 "
               f"interrupted (SIGINT, checkpoint written); 1 internal error.")
    scene = p.add_argument_group("scene (physics)")
    scene.add_argument("--N", type=_integer, default=DEFAULTS["N"].default,
                       help="particles, even; half small (d=1), half big (d=1.4)")
    scene.add_argument("--alpha", type=_number, default=DEFAULTS["alpha"].default,
                       help="aspect ratio d1/d2 >= 1 (1 = spheres)")
    scene.add_argument("--phi", type=_number, default=DEFAULTS["phi"].default,
                       help="packing fraction")
    scene.add_argument("--gammadot", type=_number, default=DEFAULTS["gammadot"].default,
                       help="shear rate, 1/t0")
    scene.add_argument("--mu", type=_number, default=DEFAULTS["mu"].default,
                       help="cap on the tangential dissipative force relative to the "
                            "elastic one (inf = none)")
    scene.add_argument("--k-e", type=_number, default=DEFAULTS["k_e"].default,
                       help="elastic stiffness (energy unit)")
    scene.add_argument("--k-d", type=_number, default=DEFAULTS["k_d"].default,
                       help="dissipation coefficient, m_s/t0")
    scene.add_argument("--dt", type=_number, default=DEFAULTS["dt"].default,
                       help="time step, t0")
    scene.add_argument("--integrator", choices=INTEGRATORS,
                       default=DEFAULTS["integrator"].default, help="time integrator")
    scene.add_argument("--contact-tolerance", type=_number,
                       default=DEFAULTS["contact_tolerance"].default,
                       help="contact-solver tolerance on lambda (dimensionless)")
    scene.add_argument("--skin", type=_number, default=DEFAULTS["skin"].default,
                       help="neighbour-list skin, d_s")
    scene.add_argument("--seed", type=_integer, default=DEFAULTS["seed"].default,
                       help="seed of the random initial state")
    run = p.add_argument_group("run")
    run.add_argument("--warmup-strain", type=_number, default=spec.warmup_strain,
                     help="strain run first and discarded (dimensionless)")
    run.add_argument("--strain", type=_number, default=spec.strain,
                     help="production strain, sampled (dimensionless)")
    run.add_argument("--sample-interval", type=_number, default=spec.sample_interval,
                     help="strain between samples (dimensionless)")
    run.add_argument("--measure", default="all",
                     help=f"comma-separated measurement groups: {', '.join(GROUPS)} "
                          f"or all")
    run.add_argument("--out", required=True,
                     help="output netCDF file (written only when the run is complete)")
    run.add_argument("--init-from", default=None, metavar="FILE.nc",
                     help="start from the final configuration of an earlier run file "
                          "(same N, alpha, phi; velocities rescaled to --gammadot)")
    run.add_argument("--threads", type=_positive_int, default=None,
                     help="numba threads (None: NUMBA_NUM_THREADS or all cores)")
    run.add_argument("--quiet", action="store_true",
                     help="no progress bar or notes on stderr")
    ck = p.add_argument_group("checkpoints")
    ck.add_argument("--checkpoint", default=None, metavar="FILE.npz",
                    help="checkpoint file (None: <out>.checkpoint.npz)")
    ck.add_argument("--checkpoint-every", type=_number,
                    default=spec.checkpoint_every_seconds,
                    help="wall-clock seconds between checkpoints (inf = never)")
    ck.add_argument("--checkpoint-every-strain", type=_number,
                    default=spec.checkpoint_every_strain,
                    help="strain between checkpoints (inf = never)")
    ck.add_argument("--max-wall-time", type=_number, default=None,
                    help=f"seconds after which to stop cleanly with a checkpoint and "
                         f"exit {EXIT_RESUME}")
    ck.add_argument("--restart", action="store_true",
                    help="ignore an existing checkpoint (and output) and start over")
    ck.add_argument("--stop-at-fraction", type=_fraction, default=None, metavar="k/K",
                    help="run one segment of a run split over several jobs: stop at "
                         "whole step floor(k S / K) of the run's S steps and write the "
                         "state there, as a checkpoint, to --out (exit 0)")
    ck.add_argument("--resume-from", default=None, metavar="FILE.npz",
                    help="start from this checkpoint of the same run (e.g. the previous "
                         "segment's --out) unless --checkpoint already exists")
    p.set_defaults(handler=_run_run)


class _Progress:
    """Progress bar on stderr: strain done, speed, time left. Redrawn in
    place on a terminal (at most 5 times a second), a line every 30 s
    otherwise."""

    def __init__(self, stream):
        self.stream = stream
        self.tty = stream.isatty()
        self.last = -math.inf
        self.open = False

    def __call__(self, phase, step, total, strain, total_strain, speed, left):
        import time
        now = time.monotonic()
        done = step >= total
        if not done and now - self.last < (0.2 if self.tty else 30.0):
            return
        self.last = now
        width = 24
        filled = int(width * step / total) if total else width
        bar = "#" * filled + "." * (width - filled)
        line = (f"{phase:10s} [{bar}] strain {strain:.4g}/{total_strain:.4g} "
                f"{speed:.3g} particle-steps/s, {_duration(left)} left")
        if self.tty:
            self.stream.write("\r" + line + "\x1b[K")
            self.open = True
            if done:
                self.stream.write("\n")
                self.open = False
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def note(self, message):
        if self.open:
            self.stream.write("\n")
            self.open = False
        self.stream.write(message + "\n")
        self.stream.flush()


def _duration(seconds):
    if not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def _run_run(args):
    from . import run

    scene = Scene(N=args.N, alpha=args.alpha, phi=args.phi, gammadot=args.gammadot,
                  mu=args.mu, k_e=args.k_e, k_d=args.k_d, dt=args.dt,
                  integrator=args.integrator, contact_tolerance=args.contact_tolerance,
                  skin=args.skin, seed=args.seed)
    spec = run.RunSpec(warmup_strain=args.warmup_strain, strain=args.strain,
                       sample_interval=args.sample_interval, measure=args.measure,
                       checkpoint_every_seconds=args.checkpoint_every,
                       checkpoint_every_strain=args.checkpoint_every_strain)
    if args.init_from is not None and not os.path.isfile(args.init_from):
        raise run.RunError(f"--init-from {args.init_from}: no such file")
    if args.resume_from is not None and not os.path.isfile(args.resume_from):
        raise run.RunError(f"--resume-from {args.resume_from}: no such file")
    segment_end = None
    if args.stop_at_fraction is not None:
        k, K = args.stop_at_fraction
        segment_end = run.Schedule.of(scene, spec).total_steps * k // K
    progress = None if args.quiet else _Progress(sys.stderr)
    log = (lambda message: None) if args.quiet else progress.note
    outcome = run.execute(scene, spec, args.out, checkpoint=args.checkpoint,
                          restart=args.restart, init_from=args.init_from,
                          max_wall_time=args.max_wall_time, progress=progress, log=log,
                          handle_signals=True, threads=args.threads,
                          resume_from=args.resume_from, segment_end=segment_end)
    if outcome.status == "segment":
        return 0
    if outcome.status == "stopped":
        import signal
        if outcome.reason == f"signal {signal.SIGINT.name}":
            return run.EXIT_INTERRUPTED
        return run.EXIT_RESUME
    if not args.quiet:
        s = outcome.summary
        parts = [f"{name} = {s[name][0]:.4g} +- {s[name][1]:.2g}"
                 for name in ("p", "sigma", "z", "power_balance") if name in s]
        log(f"wrote {outcome.out}" + (": " + ", ".join(parts) if parts else ""))
    return 0


def build_parser():
    parser = _OneLineParser(
        prog="python -m engine",
        description="Sheared bidisperse spheroids near jamming (units: d_s, k_e, m_s).")
    subparsers = parser.add_subparsers(dest="command", required=True,
                                       parser_class=_OneLineParser)
    _add_bench(subparsers)
    _add_run(subparsers)
    return parser


def main(argv=None):
    from .checkpoint import CheckpointError
    from .output import OutputError
    from .run import EXIT_UNSTABLE, RunError
    from .system import InstabilityError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (SceneError, RunError, CheckpointError, OutputError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except InstabilityError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_UNSTABLE
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as error:  # noqa: BLE001 - one line, never a traceback
        if os.environ.get("SHEARJAM_TRACEBACK"):
            raise
        message = " ".join(str(error).split())
        print(f"error: internal: {type(error).__name__}: {message}", file=sys.stderr)
        return 1
