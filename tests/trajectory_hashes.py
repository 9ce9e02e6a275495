"""Print, as one JSON line, the SHA-256 of short trajectories' final states.

Run as ``python tests/trajectory_hashes.py VARIANT ...`` (names from
``VARIANTS``) by ``tests/test_cache_determinism.py``, in fresh processes
that share one ``NUMBA_CACHE_DIR``. For each variant it prints the hashes of
``pos``, ``vel``, ``omega`` and ``quat`` after ``STEPS`` steps, of the
measured sums (``engine.measure.Sampler.raw_sums``) where the variant asks for
them, and how many variants of ``integrate.advance`` this process compiled
and how many it loaded from the cache.
"""
import hashlib
import json
import sys

import numba

from engine import Scene, System, integrate
from engine.measure import Sampler

BASE = dict(N=128, phi=0.66, gammadot=1e-3, seed=3)

#: name: (scene fields, threads, whether to hash the measured sums too).
#: ``alpha = 2`` is slender (most listed pairs apart; "screened" is from when
#: its force pass screened its pairs first, kept as the stored hashes' key);
#: two threads take the path of the pairs that cross thread blocks.
VARIANTS = {
    "spheres": (dict(alpha=1.0), 1, False),
    "spheroids": (dict(alpha=1.5), 1, False),
    "screened spheroids": (dict(alpha=2.0), 1, False),
    "capped spheroids": (dict(alpha=1.5, mu=0.1), 1, True),
    "capped spheroids, 2 threads": (dict(alpha=1.5, mu=0.1), 2, False),
    "capped spheres": (dict(alpha=1.0, mu=0.1), 1, False),
}

STEPS = 200


def _sha(array):
    return hashlib.sha256(array.tobytes()).hexdigest()


def hashes(name):
    fields, threads, measured = VARIANTS[name]
    scene = Scene(**BASE, **fields)
    numba.set_num_threads(threads)
    system = System.create(scene)
    system.advance_steps(STEPS)
    out = {array: _sha(getattr(system, array)) for array in ("pos", "vel", "omega", "quat")}
    if measured:
        pair_sums, particle_sums = Sampler(scene).raw_sums(system)
        out["measured"] = _sha(pair_sums) + _sha(particle_sums)
    return out


def main(names):
    result = {name: hashes(name) for name in names}
    stats = integrate.advance.stats
    result["advance"] = {"compiled": sum(stats.cache_misses.values()),
                         "loaded": sum(stats.cache_hits.values())}
    print(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1:])
