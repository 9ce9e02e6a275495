"""Benchmark (not a test): what the numbering of the particles costs.

    .venv/bin/python tests/numbering_bench.py --N 65536 --alpha 1.0 --threads 1

Prepares a system (``System.create``, then a strain of 0.01), and steps four
copies in turn for ``--rounds`` rounds, so that all see the same machine:
the small reference system (``--small-N``, default 1024), the large one as
prepared, the large one with its particles shuffled among their own species
(a numbering scrambled as a long run would leave it, kept), and the same
shuffled state numbered anew once (``System.rebuild_neighbours(renumber=
True)``). Prints one JSON line per copy with the fastest and the median ns
per particle-step. Takes about 2 (spheres) to 5 minutes at N = 65536,
mostly the preparation. docs/performance.md, "Numbering anew at rebuilds".
"""
import argparse
import json
import time

import numba
import numpy as np

from engine import Scene, System

ARRAYS_BY_PARTICLE = ("pos", "vel", "omega", "quat")


def prepared_state(n, alpha, phi, gammadot, seed):
    system = System.create(Scene(N=n, alpha=alpha, phi=phi, gammadot=gammadot,
                                 seed=seed))
    system.advance_strain(0.01)
    return system.state()


def shuffled_within_species(state, n, seed):
    """The state with evens and odds shuffled among themselves (sizes kept),
    without its pair list (rebuilt by ``System``)."""
    rng = np.random.default_rng(seed)
    order = np.empty(n, dtype=np.int64)
    order[0::2] = rng.permutation(np.arange(0, n, 2))
    order[1::2] = rng.permutation(np.arange(1, n, 2))
    shuffled = {name: value[order] for name, value in state.items()
                if name in ARRAYS_BY_PARTICLE and np.ndim(value) == 2
                and value.shape[0] == n}
    for name in ("step", "offset", "strain_start"):
        shuffled[name] = state[name]
    return shuffled


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=65536)
    parser.add_argument("--small-N", type=int, default=1024)
    parser.add_argument("--alpha", type=float, default=1.0)
    parser.add_argument("--phi", type=float, default=0.652)
    parser.add_argument("--gammadot", type=float, default=1e-4)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--rounds", type=int, default=12)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    numba.set_num_threads(args.threads)
    scene = Scene(N=args.N, alpha=args.alpha, phi=args.phi, gammadot=args.gammadot,
                  seed=args.seed)
    small = Scene(N=args.small_N, alpha=args.alpha, phi=args.phi,
                  gammadot=args.gammadot, seed=args.seed)
    large_state = prepared_state(args.N, args.alpha, args.phi, args.gammadot, args.seed)
    shuffled = shuffled_within_species(large_state, args.N, args.seed)
    systems = {
        f"N {args.small_N}, as prepared": System(small, prepared_state(
            args.small_N, args.alpha, args.phi, args.gammadot, args.seed)),
        f"N {args.N}, as prepared": System(scene, large_state),
        f"N {args.N}, shuffled": System(scene, shuffled),
        f"N {args.N}, shuffled, then renumbered": System(scene, shuffled),
    }
    systems[f"N {args.N}, shuffled, then renumbered"].rebuild_neighbours(renumber=True)
    for system in systems.values():
        system.renumbers = False  # each copy keeps the numbering it has now
        system.advance_steps(5)
    # About the same wall time per copy and round.
    particle_steps = 10 * args.N
    times = {name: [] for name in systems}
    for _ in range(args.rounds):
        for name, system in systems.items():
            steps = max(1, particle_steps // system.scene.N)
            started = time.perf_counter()
            system.advance_steps(steps)
            elapsed = time.perf_counter() - started
            times[name].append(elapsed / steps / system.scene.N * 1e9)
    for name, values in times.items():
        print(json.dumps({"system": name, "alpha": args.alpha, "threads": args.threads,
                          "ns_per_particle_step_min": round(min(values), 1),
                          "ns_per_particle_step_median": round(float(np.median(values)), 1),
                          "rounds": args.rounds}), flush=True)


if __name__ == "__main__":
    main()
