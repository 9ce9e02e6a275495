"""Benchmark (not a test): the engine of another tree against this one, in
one process, on copies of one state stepped in turn.

    git worktree add ../base COMMIT
    NUMBA_NUM_THREADS=1 .venv/bin/python tests/tree_ab_bench.py --base ../base/engine \\
        --alpha 1.0 --N 1024 65536

On a host whose speed changes by 2x within minutes, two trees timed one
after the other say little about a 10 % change. Here the other tree's
``engine`` is imported as the package ``engine_base`` beside this tree's
``engine``; for each ``N`` one state is prepared (``System.create``, a
strain of 0.01 at ``phi = 0.652``, ``gammadot = 1e-4``), each engine makes
its ``System`` from it, and the copies are stepped in turn for ``--rounds``
rounds of about the same work, timed by process CPU time. Prints one JSON
line per ``N``: the fastest and the median ns per particle-step of each
tree and the median over the rounds of base / this (above 1: this tree is
faster), and whether the two copies ended in the same positions, bit for bit
(they should, unless the change alters the order of the sums). With
``--blocks 2 --threads 1`` both copies cut the force sum as two threads
would and do both blocks' work on one thread: a change to the cut's own
work, timed without a second thread's noise.
"""
import argparse
import importlib.util
import json
import sys
import time

import numba
import numpy as np

import engine


def load_engine(path):
    """The package at ``path`` (an ``engine`` directory) as ``engine_base``."""
    spec = importlib.util.spec_from_file_location(
        "engine_base", f"{path}/__init__.py", submodule_search_locations=[path])
    if spec is None:
        raise SystemExit(f"tree_ab_bench: no package at {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules["engine_base"] = module
    spec.loader.exec_module(module)
    return module


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", required=True, help="the other tree's engine directory")
    parser.add_argument("--alpha", type=float, default=1.0)
    parser.add_argument("--N", type=int, nargs="+", default=[1024, 65536])
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=1.0,
                        help="about this much work per copy and round")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--blocks", type=int, default=None,
                        help="cut the force sum in this many blocks (System.blocks): "
                             "with --threads 1, the cut's work on one thread")
    args = parser.parse_args()
    numba.set_num_threads(args.threads)
    base = load_engine(args.base)
    copies = []
    for n in args.N:
        fields = dict(N=n, alpha=args.alpha, phi=0.652, gammadot=1e-4, seed=0)
        prepared = engine.System.create(engine.Scene(**fields))
        prepared.advance_strain(0.01)
        state = prepared.state()
        # a first guess at the speed, ns per particle-step, for the round's steps
        guess = 100.0 if args.alpha == 1.0 else 300.0
        steps = max(20, int(args.seconds * 1e9 / (guess * n)))
        for tree, package in (("base", base), ("this", engine)):
            system = package.System(package.Scene(**fields), state)
            system.blocks = args.blocks
            system.compile_kernels()
            system.advance_steps(20)
            copies.append((tree, n, system, steps))
    times = {(tree, n): [] for tree, n, _, _ in copies}
    for _ in range(args.rounds):
        for tree, n, system, steps in copies:
            started = time.process_time()
            system.advance_steps(steps)
            times[(tree, n)].append((time.process_time() - started) / (steps * n) * 1e9)
    for n in args.N:
        base_times, these = times[("base", n)], times[("this", n)]
        pair = [system for _, m, system, _ in copies if m == n]
        print(json.dumps({
            "alpha": args.alpha, "N": n, "threads": args.threads, "blocks": args.blocks,
            "rounds": args.rounds,
            "base_ns_min": round(min(base_times), 1),
            "this_ns_min": round(min(these), 1),
            "base_ns_median": round(float(np.median(base_times)), 1),
            "this_ns_median": round(float(np.median(these)), 1),
            "base_over_this": round(float(np.median(np.divide(base_times, these))), 3),
            "same_bits": bool(np.array_equal(pair[0].pos, pair[1].pos))}))


if __name__ == "__main__":
    main()
