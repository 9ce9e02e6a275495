"""Command line of the engine: ``python -m engine {bench} ...``.

Every bad input ends in a one-line message on stderr and exit status 2,
never a traceback.
"""
import argparse
import sys

from .scene import INTEGRATORS, Scene, SceneError

DEFAULTS = Scene.__dataclass_fields__


def _positive_int(text):
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def _add_bench(subparsers):
    p = subparsers.add_parser(
        "bench", help="steady-state speed in particle-steps per second (JSON lines)",
        description="Prints one JSON line per scene with the steady-state speed in "
                    "particle-steps per second (compilation and preparation excluded).")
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
    p.add_argument("--warmup-steps", type=int, default=200,
                   help="untimed steps before timing (default 200)")
    p.add_argument("--seed", type=int, default=1, help="seed of the initial state")
    p.set_defaults(handler=_run_bench)


def _run_bench(args):
    from . import bench
    return bench.main(args)


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m engine",
        description="Sheared bidisperse spheroids near jamming (units: d_s, k_e, m_s).")
    subparsers = parser.add_subparsers(dest="command", required=True)
    _add_bench(subparsers)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except SceneError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
