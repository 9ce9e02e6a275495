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

With ``--hilbert`` two more copies: the shuffled state numbered once along
a Hilbert curve through cells of about one small diameter (each species
in that order, interleaved, as ``neighbours.species_order`` does with its
slabs), stepped with the block step and with the pipelined one (whose lag
then spans every chunk: a Hilbert curve puts some neighbours far apart in
number). docs/performance.md, "A Hilbert curve instead of slabs".
"""
import argparse
import json
import time

import numba
import numpy as np

from engine import Scene, System, neighbours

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


def hilbert_index(cells, bits):
    """Index along the 3-D Hilbert curve of integer cells ``(n, 3)`` in
    ``[0, 2**bits)``: Skilling's transform (AIP Conf. Proc. 707, 381 (2004))
    from axes to the "transposed" index, vectorised over cells, then its bits
    interleaved. Consecutive indices are face-neighbouring cells
    (``_check_hilbert_index``)."""
    x = [cells[:, d].astype(np.int64) for d in range(3)]
    q = 1 << (bits - 1)
    while q > 1:  # inverse undo of the curve's rotations and reflections
        low = q - 1
        for d in range(3):
            set_here = (x[d] & q) != 0
            swap = np.where(set_here, 0, (x[0] ^ x[d]) & low)
            x[0] = np.where(set_here, x[0] ^ low, x[0] ^ swap)
            if d:
                x[d] = x[d] ^ swap
        q >>= 1
    for d in (1, 2):  # Gray encode
        x[d] = x[d] ^ x[d - 1]
    flip = np.zeros_like(x[0])
    q = 1 << (bits - 1)
    while q > 1:
        flip = np.where((x[2] & q) != 0, flip ^ (q - 1), flip)
        q >>= 1
    index = np.zeros_like(x[0])
    for b in range(bits - 1, -1, -1):
        for d in range(3):
            index = (index << 1) | (((x[d] ^ flip) >> b) & 1)
    return index


def _check_hilbert_index(bits=3):
    cells = np.stack(np.meshgrid(*[np.arange(1 << bits)] * 3, indexing="ij"),
                     axis=-1).reshape(-1, 3)
    index = hilbert_index(cells, bits)
    path = cells[np.argsort(index)]
    assert np.unique(index).size == cells.shape[0]
    assert (np.abs(np.diff(path, axis=0)).sum(axis=1) == 1).all()


def hilbert_species_order(pos, box_length, cell=1.0):
    """``neighbours.species_order`` with the folded slabs replaced by a
    Hilbert curve through cells of about ``cell``, ``x`` within a cell."""
    bits = max(1, int(np.ceil(np.log2(box_length / cell))))
    width = box_length / (1 << bits)
    cells = np.clip(np.floor(pos / width).astype(np.int64), 0, (1 << bits) - 1)
    by_space = np.lexsort((pos[:, 0], hilbert_index(cells, bits)))
    order = np.empty(pos.shape[0], dtype=np.int64)
    order[0::2] = by_space[by_space % 2 == 0]
    order[1::2] = by_space[by_space % 2 == 1]
    return order


def renumbered_along_hilbert_curve(system):
    """``system`` numbered once along ``hilbert_species_order``."""
    slabs = neighbours.species_order
    neighbours.species_order = hilbert_species_order
    try:
        system.rebuild_neighbours(renumber=True)
    finally:
        neighbours.species_order = slabs
    return system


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
    parser.add_argument("--hilbert", action="store_true",
                        help="also the state numbered along a Hilbert curve")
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
    if args.hilbert:
        _check_hilbert_index()
        for step in ("blocks", "pipelined"):
            system = renumbered_along_hilbert_curve(System(scene, shuffled))
            system.pipelines = step == "pipelined"
            systems[f"N {args.N}, shuffled, then along a Hilbert curve, {step}"] = system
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
