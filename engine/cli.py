"""Command line of the engine: ``python -m engine {bench,run} ...``.

Every bad input ends in a one-line message on stderr and exit status 2,
never a traceback. ``run`` exits with 0 when the run is complete, 75
(EX_TEMPFAIL, "resume me") when it stopped early for ``--max-wall-time`` or
SIGTERM and left a checkpoint (run the same command again to resume), 130
after SIGINT (also with a checkpoint), 3 when the run stopped with a numerical
instability (the time step is too large), and 1 on an unexpected internal error
(one line; set ``SHEARJAM_TRACEBACK=1`` for the traceback).

What ``run`` writes on stderr (``--progress``): on a terminal a progress bar
redrawn in place; otherwise (a log file, a pipe) plain lines, each starting
with the local time: one when the run starts (scene, run specification,
steps planned, fresh start, resumed or started from another run), one every
``--progress-every`` seconds of wall time and one at the end of each phase
(phase, strain and steps done of the total, speed, elapsed and estimated
time left), and one when it ends (status, wall time, output). ``--quiet``
writes nothing but errors. ``--version`` prints the package and code
versions.

With ``--stop-at-fraction``, 0 means that the run's segment is complete.

Accuracy rules (docs/stopping.md): ``--warmup auto`` ends the warm-up at the
detected steady state (between ``--warmup-min-strain`` and
``--warmup-max-strain``), ``--target NAME=ERR`` or ``NAME=PCT%`` (repeatable)
ends the production when every target error is reached (between
``--min-strain`` and ``--max-strain``), checked every ``--check-every`` of
strain; the end line then says why each phase ended. Without them the
strains are fixed, as before.
"""
import argparse
import math
import os
import sys
import time

from .scene import INTEGRATORS, Scene, SceneError


class _OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error message (no usage block)."""

    def error(self, message):
        self.exit(2, f"error: {self.prog}: {message} (see --help)\n")


def version_text():
    """``shearjam <package version> (code <code version>)``; the code
    version (``engine.checkpoint.code_version``) is the one every run file
    and checkpoint records."""
    from .checkpoint import code_version

    code = code_version()
    return f"shearjam {code.partition('+')[0]} (code {code})"


class _VersionAction(argparse.Action):
    """``--version``: computed only when asked (the code version runs git)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="print the package and code versions and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit(0)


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
    p.add_argument("--breakdown", action="store_true",
                   help="also time the phases of a step one by one (one thread) and "
                        "estimate the CPU's limit for the same work (engine.breakdown; "
                        "a table to standard error, 'breakdown' and 'limit' in the JSON)")
    p.add_argument("--sample-interval", type=float, default=1e-3,
                   help="with --breakdown: strain between samples, for the cost of "
                        "measuring per particle-step (default %(default)g)")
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
    from . import run as run_module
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
    _add_scene_options(p)
    run = _add_strain_options(p, spec)
    _add_accuracy_options(p, run_module)
    _add_run_options(run, GROUPS)
    _add_checkpoint_options(p, spec, EXIT_RESUME)
    p.set_defaults(handler=_run_run)


def _add_scene_options(p):
    """``engine run``'s scene: the physics of one run."""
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


def _add_strain_options(p, spec):
    """``engine run``'s fixed strains; returns the "run" group."""
    run = p.add_argument_group("run")
    run.add_argument("--warmup-strain", type=_number, default=spec.warmup_strain,
                     help="strain run first and discarded (dimensionless)")
    run.add_argument("--strain", type=_number, default=spec.strain,
                     help="production strain, sampled (dimensionless)")
    run.add_argument("--sample-interval", type=_number, default=spec.sample_interval,
                     help="strain between samples (dimensionless)")
    return run


def _add_accuracy_options(p, run_module):
    """``engine run``'s accuracy rules (docs/stopping.md)."""
    acc = p.add_argument_group(
        "accuracy rules (docs/stopping.md)",
        "a warm-up that ends at the detected steady state, and a production that ends "
        "when target errors are reached; the default is the fixed strains above")
    acc.add_argument("--warmup", choices=("fixed", "auto"), default="fixed",
                     help="fixed: --warmup-strain; auto: until the steady state of "
                          "--warmup-observables (MSER-5 and a drift test), between "
                          "--warmup-min-strain and --warmup-max-strain")
    acc.add_argument("--warmup-min-strain", type=_number, default=None,
                     help="with --warmup auto: strain always discarded (None: 0)")
    acc.add_argument("--warmup-max-strain", type=_number, default=None,
                     help="with --warmup auto: the warm-up ends here even if not steady "
                          "(None: --warmup-strain)")
    acc.add_argument("--warmup-observables", default=None,
                     help="with --warmup auto: comma-separated scalar series (None: "
                          f"{','.join(run_module.WARMUP_OBSERVABLES)})")
    acc.add_argument("--target", action="append", default=None, metavar="NAME=ERR",
                     help="target error of a summary value, absolute (wz_over_gammadot"
                          "=0.005) or relative (p=2%%); repeat for several: the "
                          "production ends when all are reached, between --min-strain "
                          "and --max-strain")
    acc.add_argument("--min-strain", type=_number, default=None,
                     help="with --target: the shortest production strain (None: 0)")
    acc.add_argument("--max-strain", type=_number, default=None,
                     help="with --target: the longest production strain (None: --strain)")
    acc.add_argument("--check-every", type=_number, default=None, metavar="STRAIN",
                     help="with --warmup auto or --target: strain between checks, "
                          "rounded to whole samples (None: "
                          f"{run_module.CHECK_INTERVAL:g})")


def _add_run_options(run, groups):
    """``engine run``'s measurements, files, threads and progress, into the
    "run" group."""
    run.add_argument("--measure", default="all",
                     help=f"comma-separated measurement groups: {', '.join(groups)} "
                          f"or all")
    run.add_argument("--out", required=True,
                     help="output netCDF file (written only when the run is complete)")
    run.add_argument("--init-from", default=None, metavar="FILE.nc",
                     help="start from the final configuration of an earlier run file "
                          "(same N, alpha, phi; velocities rescaled to --gammadot)")
    run.add_argument("--threads", type=_positive_int, default=None,
                     help="numba threads (None: NUMBA_NUM_THREADS or all cores)")
    run.add_argument("--quiet", action="store_true",
                     help="nothing on stderr but errors (no progress, no notes)")
    run.add_argument("--progress", choices=PROGRESS_MODES, default="auto",
                     help="progress on stderr: a bar redrawn in place, plain lines "
                          "(for log files), or auto (a bar on a terminal, else lines)")
    run.add_argument("--progress-every", type=_non_negative,
                     default=PROGRESS_EVERY_SECONDS, metavar="SECONDS",
                     help="wall-clock seconds between progress lines (0: after every "
                          "chunk of steps); the start, the end of each phase and the "
                          "end always get a line")
    run.add_argument("--version", action=_VersionAction)


def _add_checkpoint_options(p, spec, exit_resume):
    """``engine run``'s checkpoints, wall-time limit and segments."""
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
                         f"exit {exit_resume}")
    ck.add_argument("--restart", action="store_true",
                    help="ignore an existing checkpoint (and output) and start over")
    ck.add_argument("--stop-at-fraction", type=_fraction, default=None, metavar="k/K",
                    help="run one segment of a run split over several jobs: stop at "
                         "whole step floor(k S / K) of the run's S steps (with "
                         "accuracy rules: of the longest run) and write the state there, "
                         "as a checkpoint, to --out (exit 0); a run its rules end sooner "
                         "writes its finished state, which the later segments pass on")
    ck.add_argument("--resume-from", default=None, metavar="FILE.npz",
                    help="start from this checkpoint of the same run (e.g. the previous "
                         "segment's --out) unless --checkpoint already exists")



#: ``--progress`` choices.
PROGRESS_MODES = ("auto", "bar", "lines")
#: Default wall-clock seconds between progress lines.
PROGRESS_EVERY_SECONDS = 300.0


class _Progress:
    """What a run reports on stderr (module docstring): ``execute``'s
    ``progress`` callable and, through ``note``, its ``log``.

    ``mode`` "bar": redrawn in place, at most 5 times a second; "lines": a
    line at the start, every ``every`` seconds, at the end of each phase and
    at the end, each stamped with the local time."""

    def __init__(self, stream, mode, every, scene, spec, init_from):
        self.stream = stream
        self.lines = mode == "lines" or (mode == "auto" and not stream.isatty())
        self.every = every
        self.scene = scene
        self.spec = spec
        self.init_from = init_from
        self.schedule = None
        self.began = time.monotonic()
        self.last = -math.inf
        self.open = False
        self.phase = None

    def elapsed(self):
        return time.monotonic() - self.began

    def __call__(self, phase, step, total, strain, total_strain, speed, left):
        if phase in ("start", "resume"):
            self._start(phase, step, total)
            return
        now = time.monotonic()
        done = step >= total
        if self.lines:
            # the warm-up ends at the fixed schedule's step, or (--warmup auto)
            # where the first chunk of production follows a warm-up chunk
            previous, self.phase = self.phase, phase
            warmup_done = phase == "warm-up" and step == self.schedule.warmup_steps \
                and self.spec.warmup == "fixed"
            if phase == "production" and previous == "warm-up" \
                    and self.spec.warmup == "auto":
                self.write(f"warm-up done: decided at strain {strain:.6g} (step "
                           f"{step}); production goes on")
            if not (done or warmup_done or now - self.last >= self.every):
                return
            self.last = now
            share = 100.0 * step / total if total else 100.0
            self.write(f"{phase}{' done' if done or warmup_done else ''}: "
                       f"strain {strain:.6g}/{total_strain:.6g} ({share:.1f} %), "
                       f"step {step}/{total}, {speed:.3g} particle-steps/s, "
                       f"elapsed {_duration(self.elapsed())}, {_duration(left)} left")
            return
        if not done and now - self.last < 0.2:
            return
        self.last = now
        width = 24
        filled = int(width * step / total) if total else width
        bar = "#" * filled + "." * (width - filled)
        self.stream.write(f"\r{phase:10s} [{bar}] strain {strain:.4g}/{total_strain:.4g} "
                          f"{speed:.3g} particle-steps/s, {_duration(left)} left\x1b[K")
        self.open = not done
        if done:
            self.stream.write("\n")
        self.stream.flush()

    def _start(self, phase, step, total):
        import numba

        from .run import Schedule
        self.schedule = schedule = Schedule.of(self.scene, self.spec)
        scene = ", ".join(f"{name} = {_value(value)}"
                          for name, value in self.scene.as_dict().items())
        identity = self.spec.identity()
        if "targets" in identity:
            identity["targets"] = self.spec.targets_text()
        spec = ", ".join(f"{name} = {_value(value)}" for name, value in identity.items())
        if phase == "resume":
            origin = f"resumed from a checkpoint at step {step}"
        elif self.init_from is not None:
            origin = f"started from the final configuration of {self.init_from}"
        else:
            origin = "fresh start"
        planned = "steps planned" if self.spec.fixed_strains else "steps at most"
        self.write(f"start: scene {scene}; run {spec}; {total} {planned} "
                   f"({schedule.warmup_steps} warm-up, {schedule.production_steps} "
                   f"production: {schedule.samples} samples, one every "
                   f"{_steps(schedule.sample_steps)}); {origin}; "
                   f"{numba.get_num_threads()} thread(s)")
        self.last = time.monotonic()  # the next timed line comes `every` from now

    def write(self, message):
        """One line; in line mode stamped with the local time."""
        if self.open:
            self.stream.write("\n")
            self.open = False
        if self.lines:
            message = time.strftime("%Y-%m-%d %H:%M:%S ") + message
        self.stream.write(message + "\n")
        self.stream.flush()

    note = write


def _steps(count):
    return f"{count} step" + ("" if count == 1 else "s")


def _value(value):
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return ",".join(str(item) for item in value)
    return str(value)


def _duration(seconds):
    if not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def parse_target(text):
    """``NAME=ERR`` (absolute) or ``NAME=PCT%`` (relative) as a
    ``timeseries.stopping.Target``; ``ValueError`` (one line) if malformed."""
    from timeseries.stopping import Target

    name, sep, value = text.partition("=")
    name, value = name.strip(), value.strip()
    relative = value.endswith("%")
    number = value[:-1] if relative else value
    try:
        number = float(number)
    except ValueError:
        number = None
    if not sep or not name or number is None:
        raise ValueError(f"--target {text!r}: expected NAME=ERROR or NAME=PERCENT%")
    try:
        if relative:
            return Target(name, relative=number / 100.0)
        return Target(name, error=number)
    except ValueError as error:
        raise ValueError(f"--target {text!r}: {error}") from None


def _accuracy_options(args, run):
    """The ``RunSpec`` fields of the accuracy rules from the options; an
    option of a rule that is not on is refused (``RunError``)."""
    fields = {"warmup": args.warmup}
    auto = {"--warmup-min-strain": ("warmup_min_strain", args.warmup_min_strain),
            "--warmup-max-strain": ("warmup_max_strain", args.warmup_max_strain)}
    production = {"--min-strain": ("min_strain", args.min_strain),
                  "--max-strain": ("max_strain", args.max_strain)}
    for options, on, needs in ((auto, args.warmup == "auto", "--warmup auto"),
                               (production, bool(args.target), "--target")):
        for option, (field, value) in options.items():
            if value is None:
                continue
            if not on:
                raise run.RunError(f"{option} needs {needs}")
            fields[field] = value
    if args.warmup_observables is not None:
        if args.warmup != "auto":
            raise run.RunError("--warmup-observables needs --warmup auto")
        fields["warmup_observables"] = tuple(
            name.strip() for name in args.warmup_observables.split(",") if name.strip())
    if args.check_every is not None:
        if args.warmup != "auto" and not args.target:
            raise run.RunError("--check-every needs --warmup auto or --target")
        fields["check_interval"] = args.check_every
    if args.target:
        try:
            fields["targets"] = tuple(parse_target(text) for text in args.target)
        except ValueError as error:
            raise run.RunError(str(error)) from None
    return fields


def _run_run(args):
    from . import run

    scene = Scene(N=args.N, alpha=args.alpha, phi=args.phi, gammadot=args.gammadot,
                  mu=args.mu, k_e=args.k_e, k_d=args.k_d, dt=args.dt,
                  integrator=args.integrator, contact_tolerance=args.contact_tolerance,
                  skin=args.skin, seed=args.seed)
    spec = run.RunSpec(warmup_strain=args.warmup_strain, strain=args.strain,
                       sample_interval=args.sample_interval, measure=args.measure,
                       checkpoint_every_seconds=args.checkpoint_every,
                       checkpoint_every_strain=args.checkpoint_every_strain,
                       **_accuracy_options(args, run))
    if args.init_from is not None and not os.path.isfile(args.init_from):
        raise run.RunError(f"--init-from {args.init_from}: no such file")
    if args.resume_from is not None and not os.path.isfile(args.resume_from):
        raise run.RunError(f"--resume-from {args.resume_from}: no such file")
    segment_end = None
    if args.stop_at_fraction is not None:
        k, K = args.stop_at_fraction
        segment_end = run.Schedule.of(scene, spec).total_steps * k // K
    progress = None if args.quiet else _Progress(
        sys.stderr, args.progress, args.progress_every, scene, spec, args.init_from)
    log = (lambda message: None) if args.quiet else progress.note
    outcome = run.execute(scene, spec, args.out, run.RunOptions(
        checkpoint=args.checkpoint, restart=args.restart, init_from=args.init_from,
        resume_from=args.resume_from, segment_end=segment_end,
        max_wall_time=args.max_wall_time, threads=args.threads, handle_signals=True,
        progress=progress, log=log))
    if outcome.status == "segment":
        return 0
    if outcome.status == "stopped":
        import signal
        status = run.EXIT_INTERRUPTED \
            if outcome.reason == f"signal {signal.SIGINT.name}" else run.EXIT_RESUME
        if not args.quiet:
            log(f"end: stopped ({outcome.reason}), wall time "
                f"{_duration(progress.elapsed())}, checkpoint {outcome.checkpoint}, "
                f"exit {status}: run the same command to resume")
        return status
    if not args.quiet:
        s = outcome.summary
        parts = [f"{name} = {s[name][0]:.4g} +- {s[name][1]:.2g}"
                 for name in ("p", "sigma", "z", "power_balance") if name in s]
        total = outcome.attrs["wall_time"]
        sessions = f" ({_duration(total)} in all {outcome.attrs['resumes'] + 1} " \
                   f"sessions)" if outcome.attrs["resumes"] else ""
        a = outcome.attrs
        rules = ""
        if "stop_reason" in a:
            rules = (f"; warm-up: {a['warmup_reason']} (strain "
                     f"{a['warmup_discarded_strain']:.6g} discarded), production: "
                     f"{a['stop_reason']} after strain "
                     f"{a['production_steps'] * a['gammadot'] * a['dt']:.6g}")
        log(f"end: complete, wall time {_duration(progress.elapsed())}{sessions}, "
            f"wrote {outcome.out}{rules}" + (": " + ", ".join(parts) if parts else ""))
    return 0


def build_parser():
    parser = _OneLineParser(
        prog="python -m engine",
        description="Sheared bidisperse spheroids near jamming (units: d_s, k_e, m_s).")
    parser.add_argument("--version", action=_VersionAction)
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
