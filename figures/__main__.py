"""``python -m figures figN --runs R.nc --extrapolations E.nc --phi-j P.nc ...
--pdf OUT.pdf --png OUT.png``: draw one figure from its datasets;
``python -m figures cost --table COST.csv --pdf OUT.pdf --png OUT.png``: the
cost-accuracy figure from the study's table;
``python -m figures run RUN.nc --png OUT.png [--pdf OUT.pdf] [--series NAME ...]``:
the time series of one run file (docs/run-viewer.md).

``parsers()`` gives the argument parser of each of the three."""
import argparse
import importlib
import os
import sys

from .common import load, save

FIGURE_PROG = "python -m figures"
COST_PROG = "python -m figures cost"
RUN_PROG = "python -m figures run"


def _add_outputs(parser):
    """The --pdf and --png a figure is written to (both required)."""
    parser.add_argument("--pdf", required=True, metavar="OUT.pdf",
                        help="vector PDF to write (required)")
    parser.add_argument("--png", required=True, metavar="OUT.png",
                        help="PNG to write (required)")


def figure_parser():
    parser = argparse.ArgumentParser(
        prog=FIGURE_PROG,
        description="Draw one figure of the study from its aggregated datasets. Two "
                    "more commands: 'python -m figures cost' (the cost-accuracy figure) "
                    "and 'python -m figures run' (the time series of one run file); "
                    "each has its own --help.")
    parser.add_argument("figure", help="the figure to draw: fig2 ... fig11, a module "
                                       "figures/<figure>.py (required)")
    parser.add_argument("--runs", required=True, metavar="RUNS.nc",
                        help="the figure's aggregated runs (python -m analysis "
                             "aggregate) (required)")
    parser.add_argument("--extrapolations", required=True, metavar="EXTRAPOLATIONS.nc",
                        help="the fits Q0 + a gammadot^b of those runs (python -m "
                             "analysis extrapolate) (required)")
    parser.add_argument("--phi-j", nargs="*", default=[], metavar="PHI_J.nc",
                        help="phi_J files, one per aspect ratio (python -m analysis "
                             "phi-j) (default: none, no phi_J lines)")
    _add_outputs(parser)
    return parser


def cost_parser():
    parser = argparse.ArgumentParser(
        prog=COST_PROG, description="Draw the cost-accuracy figure from the study's "
                                    "table.")
    parser.add_argument("--table", required=True, metavar="COST.csv",
                        help="the cost-accuracy table (python -m analysis cost-table) "
                             "(required)")
    _add_outputs(parser)
    return parser


def run_parser():
    from . import run

    parser = argparse.ArgumentParser(
        prog=RUN_PROG,
        description="Draw the time series of one run file (python -m engine run) "
                    "against strain: one panel per quantity, the run's mean with its "
                    "error as a line with a band, the discarded warm-up as a grey "
                    "span. See docs/run-viewer.md.")
    parser.add_argument("run", metavar="RUN.nc",
                        help="run file written by python -m engine run (required)")
    parser.add_argument("--png", required=True, metavar="OUT.png",
                        help="PNG to write (required)")
    parser.add_argument("--pdf", default=None, metavar="OUT.pdf",
                        help="vector PDF to write as well (default: none)")
    parser.add_argument("--series", nargs="+", default=[], metavar="NAME",
                        help="quantities to draw, one panel each, or 'all' for every "
                             "one the run holds; choose from "
                             f"{', '.join(run.QUANTITIES)} "
                             f"(default: {' '.join(run.DEFAULT_SERIES)})")
    return parser


def parsers():
    """The argument parser of every command, by name."""
    return {"figure": figure_parser(), "cost": cost_parser(), "run": run_parser()}


def _cost(argv):
    import pandas as pd

    from . import cost

    args = cost_parser().parse_args(argv)
    try:
        table = pd.read_csv(args.table)
    except (OSError, ValueError) as error:
        print(f"error: cannot read the cost table {args.table}: {error}", file=sys.stderr)
        return 2
    save(cost.draw(table), args.pdf, args.png)
    print(f"wrote {args.pdf} and {args.png}")
    return 0


def _run(argv):
    import matplotlib.pyplot as plt

    from . import run

    args = run_parser().parse_args(argv)
    try:
        ds = run.read(args.run)
        fig = run.draw(ds, args.series, source=args.run)
    except run.RunViewError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    outputs = [path for path in (args.png, args.pdf) if path]
    try:
        for path in outputs:
            fig.savefig(path)
    except OSError as error:
        print(f"error: cannot write {error.filename}: {error.strerror}", file=sys.stderr)
        return 2
    finally:
        plt.close(fig)
    print(f"wrote {' and '.join(outputs)}")
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["cost"]:
        return _cost(argv[1:])
    if argv[:1] == ["run"]:
        return _run(argv[1:])
    args = figure_parser().parse_args(argv)
    try:
        module = importlib.import_module(f"figures.{args.figure}")
    except ModuleNotFoundError:
        print(f"error: no figure module figures/{args.figure}.py", file=sys.stderr)
        return 2
    try:
        data = load(args.runs, args.extrapolations, args.phi_j)
    except (OSError, ValueError) as error:
        print(f"error: cannot read the datasets of {args.figure}: {error}", file=sys.stderr)
        return 2
    try:
        figure = module.draw(data)
    except KeyError as error:
        # datasets of another kind (not made for this figure): one line, no traceback
        if os.environ.get("SHEARJAM_TRACEBACK"):
            raise
        print(f"error: cannot draw {args.figure} from {args.runs}: the datasets lack "
              f"{error} (are they this figure's datasets?)", file=sys.stderr)
        return 2
    save(figure, args.pdf, args.png)
    print(f"wrote {args.pdf} and {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
