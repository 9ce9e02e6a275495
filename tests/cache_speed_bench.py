"""Benchmark (not a test): the step's speed with its kernels compiled in the
process against loaded from numba's on-disk cache.

    .venv/bin/python tests/cache_speed_bench.py --N 4096 --alpha 1.0

Runs ``--processes`` fresh Python processes one after the other on one
empty ``NUMBA_CACHE_DIR`` (a temporary folder): the first compiles every
kernel and fills the cache, the later ones load from it. Each prepares the
same scene (``System.create``), steps it on one thread with the pipelined
step and with the block step (``System.pipelines``), ``--rounds`` rounds of
``--steps`` steps each, and prints one JSON line: the fastest round of
each, in ns per particle-step. The two caches must give the same speed (and
they give the same bits: tests/test_cache_determinism.py). They did not
before ``integrate.step_entry_point``: the sphere pipelined step loaded
from the cache ran 1.75x slower (docs/performance.md, "The cache and the
pipelined step"). About 1 minute for spheres at ``N = 4096``.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def one_process(n, alpha, rounds, steps):
    """Time the two steps in this process; return the JSON dict."""
    import numba
    from engine import Scene, System
    numba.set_num_threads(1)
    started = time.perf_counter()
    system = System.create(Scene(N=n, alpha=alpha, phi=0.652, gammadot=1e-4, seed=0))
    system.advance_steps(5)
    result = {"N": n, "alpha": alpha, "create_and_compile_seconds":
              round(time.perf_counter() - started, 1)}
    for pipelined in (True, False):
        system.pipelines = pipelined
        system.advance_steps(5)
        times = []
        for _ in range(rounds):
            began = time.perf_counter()
            system.advance_steps(steps)
            times.append((time.perf_counter() - began) / steps / n * 1e9)
        result["pipelined" if pipelined else "blocks"] = round(min(times), 1)
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=4096)
    parser.add_argument("--alpha", type=float, default=1.0)
    parser.add_argument("--processes", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(one_process(args.N, args.alpha, args.rounds, args.steps)))
        return
    with tempfile.TemporaryDirectory() as cache:
        path = os.pathsep.join(filter(None, [REPOSITORY, os.environ.get("PYTHONPATH")]))
        environment = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_NUM_THREADS="1",
                           PYTHONPATH=path)
        for process in range(args.processes):
            output = subprocess.run(
                [sys.executable, __file__, "--child", "--N", str(args.N), "--alpha",
                 str(args.alpha), "--rounds", str(args.rounds), "--steps", str(args.steps)],
                env=environment, check=True, capture_output=True, text=True).stdout
            result = json.loads(output.splitlines()[-1])
            result["cache"] = "empty" if process == 0 else "warm"
            print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
