"""Benchmark (not a test): the bench table of issue #17, the cost per
particle-step at two sizes on one and two threads, measured in turn.

    NUMBA_NUM_THREADS=2 .venv/bin/python tests/size_bench.py --alpha 1.02

Prepares ``--small-N`` and ``--N`` (``System.create``, then a strain of
0.01 at ``phi = 0.652``, ``gammadot = 1e-4``), makes one copy of each per
thread count, plus one of ``--N`` on one thread that takes the block step
instead of the pipelined one (``"step": "blocks"``: the step before the
pipeline), and steps the copies in turn for ``--rounds`` rounds (about the
same wall time each), so that all see the same machine; prints one JSON line
per copy with the fastest and the median ns per particle-step. About 4
minutes for spheres, 8 for ``alpha = 1.02``. docs/performance.md, "Large N".
"""
import argparse
import json
import time

import numba
import numpy as np

from engine import Scene, System


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--alpha", type=float, default=1.0)
    parser.add_argument("--N", type=int, default=65536)
    parser.add_argument("--small-N", type=int, default=1024)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--rounds", type=int, default=10)
    args = parser.parse_args()
    if max(args.threads) > numba.config.NUMBA_NUM_THREADS:
        parser.error(f"--threads {max(args.threads)} exceeds NUMBA_NUM_THREADS = "
                     f"{numba.config.NUMBA_NUM_THREADS}")
    copies = {}
    for n in (args.small_N, args.N):
        scene = Scene(N=n, alpha=args.alpha, phi=0.652, gammadot=1e-4, seed=0)
        prepared = System.create(scene)
        prepared.advance_strain(0.01)
        state = prepared.state()
        for threads in args.threads:
            copies[(n, threads, "")] = System(scene, state)
    blocks = System(scene, state)  # the last scene prepared: --N
    blocks.pipelines = False
    copies[(args.N, 1, "blocks")] = blocks
    for (n, threads, _), system in copies.items():
        numba.set_num_threads(threads)
        system.advance_steps(5)  # the block plan of this thread count
    particle_steps = 10 * args.N
    times = {key: [] for key in copies}
    for _ in range(args.rounds):
        for key, system in copies.items():
            n, threads, _ = key
            numba.set_num_threads(threads)
            steps = max(1, particle_steps // n)
            started = time.perf_counter()
            system.advance_steps(steps)
            times[key].append((time.perf_counter() - started) / steps / n * 1e9)
    for (n, threads, kind), values in times.items():
        step = kind or ("pipelined" if copies[(n, threads, kind)].pipelines and threads == 1
                        else "blocks")
        print(json.dumps({"alpha": args.alpha, "N": n, "threads": threads, "step": step,
                          "ns_per_particle_step_min": round(min(values), 1),
                          "ns_per_particle_step_median": round(float(np.median(values)), 1),
                          "rounds": args.rounds}), flush=True)


if __name__ == "__main__":
    main()
