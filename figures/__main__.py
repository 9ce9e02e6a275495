"""``python -m figures figN --runs R.nc --extrapolations E.nc --phi-j P.nc ...
--pdf OUT.pdf --png OUT.png``: draw one figure from its datasets;
``python -m figures cost --table COST.csv --pdf OUT.pdf --png OUT.png``: the
cost-accuracy figure from the study's table."""
import argparse
import importlib
import os
import sys

from .common import load, save


def _cost(argv):
    import pandas as pd

    from . import cost

    parser = argparse.ArgumentParser(prog="python -m figures cost")
    parser.add_argument("--table", required=True, help="cost.csv (python -m analysis "
                                                       "cost-table)")
    parser.add_argument("--pdf", required=True)
    parser.add_argument("--png", required=True)
    args = parser.parse_args(argv)
    try:
        table = pd.read_csv(args.table)
    except (OSError, ValueError) as error:
        print(f"error: cannot read the cost table {args.table}: {error}", file=sys.stderr)
        return 2
    save(cost.draw(table), args.pdf, args.png)
    print(f"wrote {args.pdf} and {args.png}")
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["cost"]:
        return _cost(argv[1:])
    parser = argparse.ArgumentParser(prog="python -m figures")
    parser.add_argument("figure", help="fig2 ... fig11")
    parser.add_argument("--runs", required=True)
    parser.add_argument("--extrapolations", required=True)
    parser.add_argument("--phi-j", nargs="*", default=[])
    parser.add_argument("--pdf", required=True)
    parser.add_argument("--png", required=True)
    args = parser.parse_args(argv)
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
