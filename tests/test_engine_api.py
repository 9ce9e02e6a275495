"""The engine's front end: reproducibility, specialisation, the bench command."""
import json
import subprocess
import sys

import numba
import numpy as np
import pytest

from engine import Scene, System
from engine import integrate, specialise
from engine.forces import COMPUTED_CROSSING_COSTS, WINDOWED_CROSSING_COSTS, block_plan
from engine.records import new_scratch

SPHERES = Scene(N=128, alpha=1.0, phi=0.62, gammadot=1e-2, dt=0.05)
SPHEROIDS = Scene(N=128, alpha=1.5, phi=0.62, gammadot=1e-2, dt=0.05)


def _run(scene, steps, threads):
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        system = System.create(scene)
        system.advance_steps(steps)
        return system
    finally:
        numba.set_num_threads(previous)


@pytest.mark.parametrize("scene", [SPHERES, SPHEROIDS], ids=["spheres", "spheroids"])
def test_same_seed_same_trajectory_any_thread_count(scene):
    """Pair terms are summed per particle in a fixed order, so a run is
    determined by its scene alone: bit for bit on 1 or 2 threads."""
    one = _run(scene, 300, 1)
    two = _run(scene, 300, min(2, numba.config.NUMBA_NUM_THREADS))
    for name in ("pos", "vel", "omega", "quat"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name


@pytest.mark.parametrize("scene", [SPHERES, SPHEROIDS.replace(mu=0.1),
                                   SPHEROIDS.replace(alpha=2.0)],
                         ids=["spheres", "capped spheroids", "slender spheroids"])
def test_force_sum_is_the_same_for_any_number_of_blocks(scene):
    """The force sum cuts the particles into blocks (one per thread): forces,
    torques and warm starts are bit for bit the same for 1, 2, 3, 7 and N
    blocks (N: every pair stored, then summed per particle; for spheroids
    the block passes solve their pairs in windows of
    ``forces.PAIR_WINDOW``, which N blocks of one particle each cut
    short)."""
    system = _run(scene, 20, 1)
    results = []
    for blocks in (1, 2, 3, 7, scene.N):
        force, torque = np.zeros((scene.N, 3)), np.zeros((scene.N, 3))
        lam = system.pair_lam.copy()
        block_bounds, crossing = block_plan(system._first, system.partner, scene.N, blocks,
                                            WINDOWED_CROSSING_COSTS, np.full(blocks, 1 / blocks))
        assert block_bounds[0] == 0 and block_bounds[-1] == scene.N
        assert np.all(np.diff(block_bounds) >= 1)
        block_of = np.searchsorted(block_bounds, np.arange(scene.N), side="right") - 1
        np.testing.assert_array_equal(
            crossing, np.flatnonzero(block_of[system._first] != block_of[system.partner]))
        scratch = new_scratch(scene.N, system.pair_count(), block_bounds, crossing,
                              system.variant.spheroid)
        config = system._configuration()._replace(axis=np.zeros((scene.N, 3)),
                                                  force=force, torque=torque)
        iterations = specialise.call(
            integrate.evaluate_forces, system._pairs(lam), config, system._bodies,
            system._params, scratch, system.variant.spheroid, system.variant.capped)
        results.append((force, torque, lam, iterations))
    assert np.abs(results[0][0]).max() > 0
    for force, torque, lam, iterations in results[1:]:
        assert np.array_equal(force, results[0][0])
        assert np.array_equal(torque, results[0][1])
        assert np.array_equal(lam, results[0][2])
        assert iterations == results[0][3]


@pytest.mark.parametrize("alpha", [1.0, 2.0])
@pytest.mark.parametrize("costs", [WINDOWED_CROSSING_COSTS, COMPUTED_CROSSING_COSTS],
                         ids=["crossing pass", "computed by both blocks"])
def test_thread_blocks_are_cut_to_their_shares_of_the_work(alpha, costs):
    """Pairs are listed in the row of their lower-numbered member, so the
    first of two blocks of equal size holds every crossing pair in its rows,
    and a pass in windows tests them once more. ``block_plan`` cuts where
    each block's work, an own pair counting 1 and a crossing pair
    ``costs[0]`` in its rows and ``costs[1]`` in the other member's block,
    is its share of the total (equal shares, and the unequal ones of a team
    whose threads ran at different speeds), to within 2 % of the total."""
    system = _run(SPHERES.replace(N=1024, alpha=alpha, phi=0.65), 20, 1)
    first, partner = system._first, system.partner
    for shares in ([0.5, 0.5], [1 / 3, 1 / 3, 1 / 3], [0.6, 0.4], [0.25, 0.45, 0.3]):
        blocks = len(shares)
        bounds, crossing = block_plan(first, partner, 1024, blocks, costs, np.array(shares))
        block_of = np.searchsorted(bounds, np.arange(1024), side="right") - 1
        own = block_of[first] == block_of[partner]
        work = (np.bincount(block_of[first], weights=np.where(own, 1.0, costs[0]),
                            minlength=blocks)
                + np.bincount(block_of[partner], weights=np.where(own, 0.0, costs[1]),
                              minlength=blocks))
        assert np.abs(work - np.array(shares) * work.sum()).max() < 0.01 * work.sum(), \
            (shares, work)
        if costs[1] == 0.0 and shares[0] == 1 / blocks:
            equal = np.diff(np.linspace(0, 1024, blocks + 1).round()).astype(int)
            assert not np.array_equal(np.diff(bounds), equal)  # not the equal cut
        assert np.array_equal(crossing, np.flatnonzero(~own))


def test_different_seed_different_start():
    a = System.create(SPHERES)
    b = System.create(SPHERES.replace(seed=2))
    assert not np.allclose(a.pos, b.pos)


def test_sphere_scene_does_no_root_finding_and_carries_no_orientation():
    """Spheres take the closed-form contact: no solver iterations, no
    quaternions; spheroids do iterate."""
    spheres = _run(SPHERES, 50, 1)
    assert spheres.solver_iterations == 0
    assert spheres.quat.shape == (0, 4)
    spheroids = _run(SPHEROIDS, 50, 1)
    assert spheroids.solver_iterations > 0
    assert spheroids.quat.shape == (SPHEROIDS.N, 4)


def test_kernels_are_specialised_by_literal_flags():
    """The scene's effects are compile-time constants of the step kernel, so
    no per-pair branch on them remains."""
    _run(SPHERES, 1, 1)
    signatures = [str(sig) for sig in integrate.advance.signatures]
    assert signatures and all("Literal[bool]" in sig for sig in signatures)


def test_strain_bookkeeping():
    system = System.create(SPHERES)
    system.advance_strain(0.05)
    steps = int(np.ceil(0.05 / (SPHERES.gammadot * SPHERES.dt) - 1e-9))
    assert system.step == steps
    assert system.strain == pytest.approx(0.05)
    expected_offset = (0.05 * system.box_length) % system.box_length
    assert system.offset == pytest.approx(expected_offset, rel=1e-12)


def test_bench_prints_one_json_line_per_scene():
    out = subprocess.run(
        [sys.executable, "-m", "engine", "bench", "--N", "128", "--phi", "0.6",
         "--alpha", "1.0", "--alpha", "1.2", "--seconds", "0.2", "--warmup-steps", "10",
         "--warmup-strain", "0.002", "--threads", "1"],
        capture_output=True, text=True, timeout=300, check=True)
    lines = [json.loads(line) for line in out.stdout.strip().splitlines()]
    assert [line["alpha"] for line in lines] == [1.0, 1.2]
    for line in lines:
        assert line["particle_steps_per_second"] > 0
        assert line["threads"] == 1
        # the warm-up strain sets the untimed steps: 0.002 / (1e-4 * 0.1) = 200
        assert line["warmup_steps"] == 200
        assert line["warmup_strain"] == pytest.approx(0.002)
        assert line["steps_per_neighbour_rebuild"] > 0


@pytest.mark.parametrize("option, value, named", [("--alpha", "0.5", "alpha"),
                                                  ("--warmup-strain", "-1", "warmup-strain")])
def test_bench_bad_input_is_one_line_error(option, value, named):
    out = subprocess.run([sys.executable, "-m", "engine", "bench", option, value],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0
    assert named in out.stderr and "Traceback" not in out.stderr


def test_too_large_time_step_is_reported_not_silent():
    """An explicit scheme far past its stability limit ends in a clear error
    naming the time step, not in NaN results."""
    from engine.system import InstabilityError

    scene = Scene(N=64, alpha=1.0, phi=0.62, gammadot=1e-2, dt=8.0, k_d=0.0)
    system = System.create(scene)
    with pytest.raises(InstabilityError, match="dt = 8"):
        system.advance_steps(5000)
