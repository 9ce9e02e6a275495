"""Benchmark (not a test): where the cut of the force sum into two blocks
balances their work, timed on one thread, against where ``forces.block_plan``
puts it.

    NUMBA_NUM_THREADS=1 .venv/bin/python tests/cut_balance_bench.py --alpha 1.02

A team of two threads (``integrate.team_task``) waits at every barrier for
the slower of its two blocks, so the cut should give both the same work.
Timed in a team, which block is slower is often the machine's doing (two
vCPUs that share a core, another process), so here each block's part of a
step is timed alone, on one thread: its pass over its rows
(``forces.block_forces``, after the crossing pairs' terms are stored) and
its predictor (``integrate.heun_predict``), from the warm starts of a step,
at cuts from ``--low`` to ``--high`` of ``N``, all interleaved in rounds.

Printed, one JSON line per cut and then a summary. Per cut: the median
ticks of each block's part (the CPU's time-stamp counter), the median over
rounds of block 0's time over block 1's (the two timed in the order 0, 1, 1,
0 within a round), the own pairs of each block and the crossing pairs
(which lie in block 0's rows and block 1's columns). The summary: the cut
where that ratio crosses 1 (interpolated between the two cuts around it),
the cut ``block_plan`` picks with the engine's costs
(``forces.WINDOWED_CROSSING_COSTS`` or ``COMPUTED_CROSSING_COSTS``) and the
ratio there, and the cuts it picks as one share is swept (a crossing pair
in the rows, or for spheres pair by pair in the columns), with the share
whose cut lies nearest the balanced one.
"""
import argparse
import json
import statistics

import numba
import numpy as np
from numba import literally

from engine import Scene, System, specialise
from engine.barrier import cycle_counter
from engine.breakdown import _copy_configuration
from engine.forces import (COMPUTED_CROSSING_COSTS, WINDOWED_CROSSING_COSTS, block_forces,
                           block_plan)
from engine.integrate import evaluate_forces, heun_predict
from engine.jit import kernel


@kernel(cache=False)
def block_ticks(block, reps, lam0, pairs, config, predicted, bodies, params, scratch,
                spheroid, capped):
    """Ticks of ``reps`` calls of block ``block``'s pass and predictor,
    each from the warm starts ``lam0``."""
    spheroid, capped = literally(spheroid), literally(capped)
    ticks = 0
    for _ in range(reps):
        pairs.lam[:] = lam0
        started = cycle_counter()
        block_forces(block, pairs, config, bodies, params, scratch, spheroid, capped)
        heun_predict(block, config, predicted, bodies, params, scratch, spheroid)
        ticks += cycle_counter() - started
    return ticks


def cut_counts(first, partner, cut):
    """Own pairs of blocks 0 and 1 and the crossing pairs at ``cut``."""
    in_first_block = first < cut
    crossing = in_first_block & (partner >= cut)
    return (int(np.count_nonzero(in_first_block & ~crossing)),
            int(np.count_nonzero(~in_first_block)), int(np.count_nonzero(crossing)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--alpha", type=float, default=1.02)
    parser.add_argument("--N", type=int, default=1024)
    parser.add_argument("--phi", type=float, default=0.65)
    parser.add_argument("--gammadot", type=float, default=1e-4)
    parser.add_argument("--warmup-strain", type=float, default=0.05)
    parser.add_argument("--low", type=float, default=0.40)
    parser.add_argument("--high", type=float, default=0.60)
    parser.add_argument("--cuts", type=int, default=11)
    parser.add_argument("--reps", type=int, default=20)
    parser.add_argument("--rounds", type=int, default=20)
    args = parser.parse_args()
    numba.set_num_threads(1)
    scene = Scene(N=args.N, alpha=args.alpha, phi=args.phi, gammadot=args.gammadot)
    system = System.create(scene)
    system.advance_strain(args.warmup_strain)
    system.blocks = 2
    system.advance_steps(10)
    variant = system.variant
    # as System._thread_scratch plans the cut: spheres pair by pair compute a
    # crossing pair in both blocks, and no crossing pass is left
    windowed = variant.spheroid or system.sphere_windows
    pairs, config = system._pairs(), system._configuration()
    bodies, params = system._bodies, system._params
    base = system._thread_scratch()
    lam0 = pairs.lam.copy()
    predicted = _copy_configuration(config)
    first, partner, n = system._first, system.partner, scene.N
    cuts = sorted({int(round(n * c)) for c in np.linspace(args.low, args.high, args.cuts)})
    scratches = {}
    for cut in cuts:
        bounds = np.array([0, cut, n], dtype=np.int64)
        crossing = np.flatnonzero((first < cut) & (partner >= cut) & windowed)
        scratches[cut] = base._replace(bounds=bounds, crossing=crossing.astype(np.int64))
    ticks = {(cut, b): [] for cut in cuts for b in (0, 1)}
    ratios = {cut: [] for cut in cuts}
    for round_ in range(args.rounds):
        order = cuts if round_ % 2 == 0 else cuts[::-1]
        for cut in order:
            scratch = scratches[cut]
            # the crossing pairs' stored terms for this cut, from the step's warm starts
            pairs.lam[:] = lam0
            specialise.call(evaluate_forces, pairs, config, bodies, params, scratch,
                            variant.spheroid, variant.capped)
            # blocks 0, 1, 1, 0: a drift of the machine's speed falls on both alike
            timed = {0: 0.0, 1: 0.0}
            for b in (0, 1, 1, 0):
                timed[b] += specialise.call(
                    block_ticks, b, args.reps, lam0, pairs, config, predicted, bodies,
                    params, scratch, variant.spheroid, variant.capped) / (2 * args.reps)
            for b in (0, 1):
                ticks[cut, b].append(timed[b])
            ratios[cut].append(timed[0] / timed[1])
    pairs.lam[:] = lam0
    medians = []
    for cut in cuts:
        own0, own1, crossing = cut_counts(first, partner, cut)
        medians.append(statistics.median(ratios[cut]))
        print(json.dumps({"cut": cut, "block_0_ticks": statistics.median(ticks[cut, 0]),
                          "block_1_ticks": statistics.median(ticks[cut, 1]),
                          "block_0_over_1": medians[-1], "own_pairs": [own0, own1],
                          "crossing_pairs": crossing}), flush=True)
    balanced = balanced_cut(cuts, medians)
    # the engine's costs, and the share of a crossing pair that a sweep
    # varies: in the rows where the pair is computed apart (the columns' 0),
    # in the columns where both blocks compute it (the rows' 1)
    engine_costs = WINDOWED_CROSSING_COSTS if windowed else COMPUTED_CROSSING_COSTS
    swept = 0 if windowed else 1

    def plan_cut(costs):
        return int(block_plan(first, partner, n, 2, costs, np.full(2, 0.5))[0][1])
    shares = [round(c, 2) for c in np.arange(0.0, 0.501, 0.05) + (0.0 if windowed else 0.8)]
    plan_cuts = {c: plan_cut((c, engine_costs[1]) if windowed else (engine_costs[0], c))
                 for c in shares}
    engine_cut = plan_cut(engine_costs)
    print(json.dumps({
        "summary": True, "alpha": args.alpha, "N": n, "phi": args.phi,
        "balanced_cut": balanced, "engine_costs": engine_costs, "engine_cut": engine_cut,
        "engine_cut_block_0_over_1": float(np.interp(engine_cut, cuts, medians)),
        "swept": ["rows", "columns"][swept], "plan_cut_by_share": plan_cuts,
        "share_nearest_balance": None if balanced is None else min(
            shares, key=lambda c: abs(plan_cuts[c] - balanced))}), flush=True)


def balanced_cut(cuts, ratios):
    """The cut where block 0's time over block 1's crosses 1, by linear
    interpolation between the two cuts around it (``None`` if it does not
    cross 1 in the range)."""
    for k in range(len(cuts) - 1):
        below, above = ratios[k] - 1.0, ratios[k + 1] - 1.0
        if below <= 0.0 <= above:
            return cuts[k] + (cuts[k + 1] - cuts[k]) * below / (below - above)
    return None


if __name__ == "__main__":
    main()
