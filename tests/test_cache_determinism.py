"""Bits that do not depend on numba's compilation cache (docs/determinism.md).

Three fresh processes share one empty ``NUMBA_CACHE_DIR`` and run the same
short scenes (``tests/trajectory_hashes.py``):

1. empty cache: every kernel is compiled in the process;
2. the cache of (1): those scenes load everything from it, and one more
   (capped spheres) is compiled in a process that loaded its shared callees
   (the sphere integrator stages, the neighbour list) from the cache;
3. everything loaded from the cache.

Every scene must end in the same bits (positions, velocities, angular
velocities, orientations, measured sums) in every process, on one thread and
on two.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import trajectory_hashes

pytestmark = pytest.mark.slow  # the slow tier (docs/testing.md)

SCRIPT = Path(__file__).with_name("trajectory_hashes.py")
FIRST = [name for name in trajectory_hashes.VARIANTS if name != "capped spheres"]
ALL = list(trajectory_hashes.VARIANTS)


def _run(cache_dir, names):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), NUMBA_NUM_THREADS="2")
    done = subprocess.run([sys.executable, str(SCRIPT), *names], env=env,
                          capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_same_bits_compiled_or_loaded_from_the_cache(tmp_path):
    cold = _run(tmp_path, FIRST)
    partly = _run(tmp_path, ALL)
    warm = _run(tmp_path, ALL)
    # The premise: (1) compiled everything, (2) compiled only the new scene,
    # (3) nothing (otherwise the comparison would prove nothing).
    assert cold["advance"] == {"compiled": 3, "loaded": 0}
    assert partly["advance"] == {"compiled": 1, "loaded": 3}
    assert warm["advance"] == {"compiled": 0, "loaded": 4}
    differ = []
    for name in ALL:
        runs = [run[name] for run in (cold, partly, warm) if name in run]
        differ += [f"{name}: {array}" for array in warm[name]
                   if len({run[array] for run in runs}) > 1]
    assert not differ, differ
    # One thread or two: the same trajectory.
    one, two = warm["capped spheroids"], warm["capped spheroids, 2 threads"]
    assert all(one[array] == two[array] for array in two)
