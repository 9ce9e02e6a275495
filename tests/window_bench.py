"""Benchmark (not a test): the vector solve of one window
(``contact.spheroid_contact_window``) against the number of pairs in it,
as given and padded to whole vectors (``contact.pad_window``).

    NUMBA_NUM_THREADS=1 .venv/bin/python tests/window_bench.py

The pairs are random near-contacts of spheroids with ``alpha = 1.02`` (the
same window for every count; which pairs the lanes settle does not change
the time of a loop without branches). Prints one JSON line per count: the
fastest of ``--repeats`` timings of ``--calls`` solves, in ns per window,
as given and padded. Where the count is not a multiple of
``WINDOW_VECTOR``, the pairs past the last whole vector run in LLVM's
scalar remainder of the loop (docs/performance.md, "Whole vectors in the
window solve").
"""
import argparse
import json
import time

import numba as nb
import numpy as np

from engine import contact
from engine.contact import (WINDOW_INPUT_ROWS, WINDOW_RESULTS, pad_window,
                            spheroid_contact_window)

TOLERANCE = 1e-10


def random_window(columns, seed=1):
    """A window of ``columns`` random pairs near contact (unit axes,
    semi-axes 0.51 and 0.5, separations about one diameter)."""
    rng = np.random.default_rng(seed)
    window = np.empty((WINDOW_INPUT_ROWS, columns))

    def unit_vectors():
        u = rng.normal(size=(3, columns))
        return u / np.linalg.norm(u, axis=0)

    window[contact.WINDOW_SEPARATION:contact.WINDOW_SEPARATION + 3] = (
        rng.normal(size=(3, columns)) * 0.3 + np.array([[1.0], [0.0], [0.0]]))
    window[contact.WINDOW_AXIS_I:contact.WINDOW_AXIS_I + 3] = unit_vectors()
    window[contact.WINDOW_AXIS_J:contact.WINDOW_AXIS_J + 3] = unit_vectors()
    window[contact.WINDOW_SHAPE_I:contact.WINDOW_SHAPE_I + 2] = [[0.51], [0.5]]
    window[contact.WINDOW_SHAPE_J:contact.WINDOW_SHAPE_J + 2] = [[0.51], [0.5]]
    window[contact.WINDOW_LAM_START] = 0.5
    return window


@nb.njit
def solve_repeatedly(window, count, padded, calls, result, outcome):
    """``calls`` solves of the window's first ``count`` pairs, padded first
    where ``padded``."""
    settled = 0
    for _ in range(calls):
        lanes = pad_window(window, count) if padded else count
        spheroid_contact_window(window, lanes, TOLERANCE, 1.0, result, outcome)
        settled += outcome[0]
    return settled


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--counts", type=int, nargs="+",
                        default=[8, 16, 32, 33, 36, 39, 40, 48, 56, 63, 64])
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if min(args.counts) < 1 or args.calls < 1 or args.repeats < 1:
        raise SystemExit("window_bench: counts, --calls and --repeats must be positive")
    columns = -(-max(args.counts) // contact.WINDOW_VECTOR) * contact.WINDOW_VECTOR
    window = random_window(columns)
    result = np.empty(WINDOW_RESULTS * columns)
    outcome = np.empty(columns, dtype=np.int64)
    for count in args.counts:
        line = {"pairs": count}
        for padded in (False, True):
            solve_repeatedly(window, count, padded, 10, result, outcome)  # compile, warm
            best = float("inf")
            for _ in range(args.repeats):
                started = time.perf_counter()
                solve_repeatedly(window, count, padded, args.calls, result, outcome)
                best = min(best, time.perf_counter() - started)
            line["padded_ns" if padded else "as_given_ns"] = round(best / args.calls * 1e9, 1)
        print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
