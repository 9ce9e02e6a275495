"""``python -m figures figN --runs R.nc --extrapolations E.nc --phi-j P.nc ...
--pdf OUT.pdf --png OUT.png``: draw one figure from its datasets."""
import argparse
import importlib
import os
import sys

from .common import load, save


def main(argv=None):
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
