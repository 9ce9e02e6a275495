"""Benchmark (not a test): what a second thread gives, in one process.

    NUMBA_NUM_THREADS=2 .venv/bin/python tests/thread_bench.py --alpha 1.0 \\
        --alpha 1.02 --alpha 2.0 --rounds 6

First a probe of the machine: two kinds of independent work, one task per
thread, no data shared. A chain of dependent floating-point operations
leaves most of a core's execution units idle; vector multiply-adds over
data in L1 keep them busy. Two cores run either 2x faster on two threads;
two hardware threads of one core (SMT) give about 2x on the chain but
little on the vector work, because they share the units. A JSON line per
kind and round.

Then the engine at ``--N`` (1024), one state per ``alpha`` after
``--warmup-strain``: copies of it stepped in turn, ``--steps`` a round, on
one thread, on one thread with the force sum cut in the two blocks of two
threads (``System.blocks``), on two threads with one parallel loop per
stage (``System.teams`` false) and on two threads as a team
(``integrate.team_task``). One JSON line per timing (particle-steps per
second, wall time; for the team each task's share of its time spent
waiting at barriers, and the block shares its cut has followed, carried
from round to round as in one long run), then one per ``alpha`` with the
medians over rounds of each round's speed-ups (docs/performance.md,
"Threads"). All four give the same bits, which is checked.

The cut on one thread does the work of two threads without a second
thread (timed in slices alternating with one block, ``CUT_SLICES``; the
steps are rounded down to a multiple of it). ``cut_cost``, its time over
one thread's, is what cutting the sum adds (the crossing pairs solved in a
pass of their own, their terms stored and read back), so ``2 / cut_cost``
is the most two threads can give on this engine; a team below it lost the
rest to waiting (the wait shares) or to threads that ran slower together
than alone (the machine).
"""
import argparse
import json
import statistics
import time

import numba
import numpy as np

from engine import Scene, System
from engine.bench import team_wait_share
from engine.jit import kernel


@kernel
def _dependent_chain(x, reps):
    total = 0.0
    for _ in range(reps):
        for i in range(x.shape[0]):
            value = x[i] * 1.0000001 + total * 1e-9
            total += np.sqrt(value * value + 1.0) / (value + 2.0)
    return total


@kernel
def _vector_multiply_add(x, reps):
    for _ in range(reps):
        for i in range(x.shape[0]):
            x[i] = x[i] * 0.999999 + 1e-7
    return x[0]


@kernel(parallel=True)
def _each_task(kind, data, reps):
    out = np.zeros(data.shape[0])
    for task in numba.prange(data.shape[0]):
        if kind == 0:
            out[task] = _dependent_chain(data[task], reps)
        else:
            out[task] = _vector_multiply_add(data[task], reps)
    return out


def probe(rounds):
    """Speed-ups of two threads on independent work of both kinds."""
    kinds = {"dependent chain": (0, 2048, 1000), "vector multiply-add": (1, 1024, 2000000)}
    for name, (kind, size, reps) in kinds.items():
        data = np.random.default_rng(1).random((2, size)) + 1.0
        _each_task(kind, data, 1)
        for round_ in range(rounds):
            times = []
            for threads in (1, 2):
                numba.set_num_threads(threads)
                started = time.perf_counter()
                _each_task(kind, data, reps)
                times.append(time.perf_counter() - started)
            print(json.dumps({"probe": name, "round": round_, "one_thread_s": times[0],
                              "two_threads_s": times[1],
                              "speedup": times[0] / times[1]}), flush=True)


#: Slices in which one round times one block and the cut on one thread in
#: turn, so that a change of the machine's speed falls on both alike.
CUT_SLICES = 6


def timed_round(systems, ways, steps):
    """Wall time and steps of each way's system in one round of ``steps`` (a
    multiple of ``CUT_SLICES``): the two ways on one thread in
    ``CUT_SLICES`` alternating slices, then each on two threads in one
    go."""
    seconds = dict.fromkeys(systems, 0.0)
    done = dict.fromkeys(systems, 0)
    one_thread = [name for name in systems if ways[name][0] == 1]
    numba.set_num_threads(1)
    for slice_ in range(CUT_SLICES):
        for name in one_thread if slice_ % 2 == 0 else one_thread[::-1]:
            seconds[name] += _timed(systems[name], steps // CUT_SLICES)
            done[name] += steps // CUT_SLICES
    for name in systems:
        if name not in one_thread:
            numba.set_num_threads(ways[name][0])
            seconds[name] = _timed(systems[name], steps)
            done[name] = steps
    return seconds, done


def _timed(system, steps):
    started = time.perf_counter()
    system.advance_steps(steps)
    return time.perf_counter() - started


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--alpha", type=float, action="append")
    parser.add_argument("--N", type=int, default=1024)
    parser.add_argument("--phi", type=float, default=0.65)
    parser.add_argument("--gammadot", type=float, default=1e-4)
    parser.add_argument("--warmup-strain", type=float, default=0.05)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args()
    if numba.config.NUMBA_NUM_THREADS < 2:
        parser.error("run with NUMBA_NUM_THREADS=2 (numba has one thread)")
    probe(args.rounds)
    # every way takes the same steps, or their end states would differ
    steps = CUT_SLICES * max(1, args.steps // CUT_SLICES)
    ways = {"one thread": (1, None, False), "one thread, two blocks": (1, 2, False),
            "two threads, loops": (2, None, False), "two threads, team": (2, None, True)}
    for alpha in args.alpha or [1.0, 1.02, 2.0]:
        numba.set_num_threads(1)
        scene = Scene(N=args.N, alpha=alpha, phi=args.phi, gammadot=args.gammadot)
        start = System.create(scene)
        start.advance_strain(args.warmup_strain)
        state = start.state()
        speeds = {name: [] for name in ways}
        team_shares = None
        for round_ in range(args.rounds):
            systems = {}
            for name, (threads, blocks, teams) in ways.items():
                numba.set_num_threads(threads)
                systems[name] = system = System(scene, state)
                system.blocks = blocks
                system.teams = teams
                if teams:
                    # the shares the team's cut has followed so far, as in
                    # one long run (System._follow_team)
                    system.team_shares = team_shares
                system.compile_kernels()
            seconds, done = timed_round(systems, ways, steps)
            ends = {}
            for name, system in systems.items():
                speed = args.N * done[name] / seconds[name]
                speeds[name].append(speed)
                ends[name] = system.state()
                line = {"alpha": alpha, "round": round_, "way": name,
                        "particle_steps_per_second": speed, "seconds": seconds[name]}
                if ways[name][2]:
                    line["wait_share"] = team_wait_share(system.team_ticks)
                    team_shares = system.team_shares
                    if team_shares is not None:
                        line["team_shares"] = [round(float(x), 3) for x in team_shares]
                print(json.dumps(line), flush=True)
            same = all(np.array_equal(ends[name][key], ends["one thread"][key])
                       for name in ways for key in ("pos", "vel", "omega", "quat"))
            if not same:
                raise SystemExit(f"alpha {alpha}: the four ways ended with different bits")
        one = speeds["one thread"]
        cut_cost = statistics.median(
            o / c for o, c in zip(one, speeds["one thread, two blocks"]))
        print(json.dumps({
            "summary": True, "alpha": alpha, "N": args.N, "phi": args.phi,
            "median_speed": {name: statistics.median(v) for name, v in speeds.items()},
            "loops_over_one": statistics.median(
                l / o for l, o in zip(speeds["two threads, loops"], one)),
            "team_over_one": statistics.median(
                t / o for t, o in zip(speeds["two threads, team"], one)),
            "cut_cost": cut_cost, "most_two_threads_give": 2.0 / cut_cost,
            "team_over_loops": statistics.median(
                t / l for t, l in zip(speeds["two threads, team"],
                                      speeds["two threads, loops"]))}), flush=True)


if __name__ == "__main__":
    main()
