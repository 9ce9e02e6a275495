"""Benchmark (not a test): the neighbour rebuild of another tree against
this one, in one process, on the same positions.

    git worktree add ../base COMMIT
    NUMBA_NUM_THREADS=1 .venv/bin/python tests/rebuild_ab_bench.py --base ../base/engine \\
        --N 1024 65536

For each ``N`` one state is prepared as in ``tests/tree_ab_bench.py`` (a
strain of 0.01 at ``phi = 0.652``, ``gammadot = 1e-4``); then each tree's
``neighbours.build_pair_list`` and ``neighbours.renumber_pairs`` (with the
renumbering ``species_order`` gives) run on it in turn, ``--rounds`` times.
Prints one JSON line per ``N``: the fastest time of each in milliseconds,
after a first round that compiles, and whether both trees gave the same
arrays.
"""
import argparse
import json
import time

import numba
import numpy as np

import engine
from engine import neighbours
from tree_ab_bench import load_engine


def fastest(function, arguments, rounds):
    """Fastest wall time of ``function(*arguments)`` over ``rounds`` calls
    after a first one, in ms, and the first call's result."""
    result = function(*arguments)
    times = []
    for _ in range(rounds):
        started = time.perf_counter()
        function(*arguments)
        times.append(time.perf_counter() - started)
    return min(times) * 1e3, result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", required=True, help="the other tree's engine directory")
    parser.add_argument("--alpha", type=float, default=1.0)
    parser.add_argument("--N", type=int, nargs="+", default=[1024, 65536])
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args()
    numba.set_num_threads(1)
    base = load_engine(args.base).neighbours
    for n in args.N:
        system = engine.System.create(engine.Scene(N=n, alpha=args.alpha, phi=0.652,
                                                   gammadot=1e-4, seed=0))
        system.advance_strain(0.01)
        build = (system.pos, system.particles.semi_major, system.scene.skin,
                 system.box_length, system.offset, False)
        order = neighbours.species_order(system.pos, system.box_length)
        renumber = (system.row_start, system.partner, system.pair_lam, order)
        line = {"alpha": args.alpha, "N": n, "rounds": args.rounds}
        same = True
        for name, arguments in (("build_pair_list", build), ("renumber_pairs", renumber)):
            base_ms, base_result = fastest(getattr(base, name), arguments, args.rounds)
            this_ms, this_result = fastest(getattr(neighbours, name), arguments, args.rounds)
            line[f"{name}_base_ms"] = round(base_ms, 2)
            line[f"{name}_this_ms"] = round(this_ms, 2)
            same &= all(np.array_equal(a, b) for a, b in zip(base_result, this_result))
        line["same_arrays"] = bool(same)
        print(json.dumps(line))


if __name__ == "__main__":
    main()
