"""The pipelined step of one thread (engine/integrate.py, "The pipelined step";
docs/performance.md, "Large N").

Large systems on one thread advance the two halves of a step through chunks
of consecutive particle numbers together. The step must be the block step
bit for bit (it adds every pair term in the same order), for every variant
of the scene and through neighbour rebuilds and renumberings; and the
folded numbering must keep every listed pair within a few chunks, which is
what makes the pipeline short. The systems here are small, with the
thresholds and the chunk size lowered, so that the pipeline has many
chunks and a lag well below their number.
"""
import numba
import numpy as np
import pytest

import engine.system as system_module
from engine import Scene, System, forces, integrate, neighbours
from engine.particles import Particles

STATE = ("pos", "vel", "omega", "quat", "force", "torque", "partner", "pair_lam")


@pytest.fixture
def small_pipeline(monkeypatch):
    """Renumbering and the pipeline from one particle on, chunks of 64."""
    monkeypatch.setattr(system_module, "RENUMBER_MIN_N", 1)
    monkeypatch.setattr(system_module, "PIPELINE_MIN_N", 1)
    monkeypatch.setattr(system_module, "SPHEROID_PIPELINE_MIN_N", 1)
    monkeypatch.setattr(system_module, "PIPELINE_CHUNK", 64)


def _pair(scene):
    """Two copies of one renumbered start: pipelined, and on blocks."""
    start = System.create(scene)
    start.rebuild_neighbours(renumber=True)
    state = start.state()
    pipelined, blocked = System(scene, state), System(scene, state)
    blocked.pipelines = False
    return pipelined, blocked


@pytest.mark.parametrize("scene_fields", [
    dict(alpha=1.0),
    dict(alpha=2.0, mu=0.1),  # slender: most listed pairs apart
    dict(alpha=1.5, integrator="verlet"),
], ids=["spheres", "capped screened spheroids", "spheroids, verlet"])
def test_the_pipelined_step_is_the_block_step_bit_for_bit(small_pipeline, scene_fields):
    scene = Scene(N=1536, phi=0.63, gammadot=1e-2, seed=5, **scene_fields)
    pipelined, blocked = _pair(scene)
    plan = pipelined._step_scratch()
    chunks = plan.bounds.shape[0] - 1
    # a real pipeline: the second half runs while the first is under way
    assert chunks == 24 and 0 < plan.lag < 3 * chunks // 4
    assert blocked._step_scratch().lag == -1
    strain = 0.2
    pipelined.advance_strain(strain)
    blocked.advance_strain(strain)
    assert pipelined.neighbour_rebuilds >= 2 and pipelined.renumberings >= 2
    for name in STATE:
        assert np.array_equal(getattr(pipelined, name), getattr(blocked, name)), name
    assert pipelined.solver_iterations == blocked.solver_iterations
    if scene.alpha > 1.0:
        assert pipelined.solver_iterations > 0
    assert pipelined.elastic_energy()[1] > 0


def test_a_long_lag_runs_the_halves_one_after_the_other(small_pipeline):
    """Without the folded numbering (the prepared start, whose pairs across the
    ``y`` boundary join the first and the last numbers) the lag spans every
    chunk: the second half then starts only when the first is done, and the
    step is still the block step."""
    scene = Scene(N=1536, phi=0.63, gammadot=2e-3, seed=6)
    state = System.create(scene).state()
    pipelined, blocked = System(scene, state), System(scene, state)
    blocked.pipelines = False
    plan = pipelined._step_scratch()
    assert plan.lag == plan.bounds.shape[0] - 2
    steps = 40
    pipelined.advance_steps(steps)
    blocked.advance_steps(steps)
    assert pipelined.renumberings == 0  # still the plain order
    for name in STATE:
        assert np.array_equal(getattr(pipelined, name), getattr(blocked, name)), name


def test_one_thread_pipelined_and_two_threads_on_blocks_agree(small_pipeline):
    """Two threads take the block step: the bits do not depend on the thread
    count with the pipeline either."""
    scene = Scene(N=1536, phi=0.63, gammadot=2e-3, seed=7, alpha=1.5)
    one, two = _pair(scene)
    two.pipelines = True
    one.advance_strain(0.01)
    previous = numba.get_num_threads()
    numba.set_num_threads(2)
    try:
        assert two._step_scratch().lag == -1
        two.advance_strain(0.01)
    finally:
        numba.set_num_threads(previous)
    for name in STATE:
        assert np.array_equal(getattr(one, name), getattr(two, name)), name


@pytest.mark.parametrize("threads, pipelined", [(1, True), (1, False), (2, False)],
                         ids=["pipelined", "one block", "two blocks"])
@pytest.mark.parametrize("mu", [np.inf, 0.1], ids=["uncapped", "capped"])
def test_spheres_in_windows_are_the_pass_pair_by_pair_bit_for_bit(small_pipeline, threads,
                                                                  pipelined, mu):
    """Large sphere systems take their pairs in windows, the cheap test of
    every pair first (``forces.own_sphere_pairs``): the same sums in the same
    order as the pass pair by pair, in the chunks of the pipelined step and
    in thread blocks with their crossing pairs."""
    scene = Scene(N=1536, phi=0.63, gammadot=1e-2, seed=8, mu=mu)
    windowed, single = _pair(scene)
    windowed.pipelines = single.pipelines = pipelined
    windowed.sphere_windows, single.sphere_windows = True, False
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        assert windowed._step_scratch().sphere_windows
        assert not single._step_scratch().sphere_windows
        assert (windowed._step_scratch().lag >= 0) == pipelined
        if threads > 1:
            assert windowed._step_scratch().crossing.shape[0] > 0
        windowed.advance_strain(0.1)
        single.advance_strain(0.1)
    finally:
        numba.set_num_threads(previous)
    assert windowed.neighbour_rebuilds >= 1  # the flag survives a new list
    for name in STATE:
        assert np.array_equal(getattr(windowed, name), getattr(single, name)), name
    assert windowed.elastic_energy()[1] > 0


def test_the_folded_order_keeps_pairs_across_the_boundaries_close():
    """In the plain order the pairs across the ``y`` boundary join numbers
    about ``N`` apart; folded, every pair joins numbers at most about two
    ``y`` slabs (``2 N / S``) apart, plus the rows of one ``z`` slab."""
    scene = Scene(N=4096, alpha=1.0, phi=0.6, seed=2)
    box = scene.box_length
    pos = np.random.default_rng(2).uniform(0.0, box, size=(scene.N, 3))
    semi_major = Particles.of(scene).semi_major
    slabs = int(box / neighbours.ORDER_SLAB)
    for folded, bound in ((False, None), (True, 2.5 * scene.N / slabs)):
        order = neighbours.spatial_order(pos, box, folded=folded)
        row_start, partner = neighbours.build_pair_list(
            pos[order], semi_major[order], scene.skin, box, 0.0, False)
        first = np.repeat(np.arange(scene.N), np.diff(row_start))
        spread = (partner - first).max()
        if folded:
            assert spread < bound
        else:
            assert spread > 0.9 * scene.N


def test_fold_slabs_interleaves_the_two_ends():
    ranks = neighbours.fold_slabs(np.arange(7), 7)
    assert list(ranks) == [0, 2, 4, 6, 5, 3, 1]
    assert list(neighbours.fold_slabs(np.array([-1, 7, 8]), 7)) == [0, 1, 1]
    ranks = neighbours.fold_slabs(np.arange(6), 6)
    assert sorted(ranks) == list(range(6))
    # neighbouring slabs, the last and the first included, are at most two apart
    assert np.all(np.abs(np.diff(np.append(ranks, ranks[0]))) <= 2)


def test_the_chunk_pass_is_loaded_before_the_step_that_calls_it(monkeypatch):
    """``integrate.step_entry_point``: the chunk pass is compiled or loaded on
    its own before ``advance``, so that the pipelined step runs the chunk
    pass's own machine code whether ``advance`` came from the cache or not
    (the copy linked into ``advance`` ran 1.75x slower for spheres;
    tests/cache_speed_bench.py measures it)."""
    requested = []
    original = integrate.entry_point

    def recording(kernel, *args):
        requested.append(kernel)
        return original(kernel, *args)

    monkeypatch.setattr(integrate, "entry_point", recording)
    system = System.create(Scene(N=64, alpha=1.0, phi=0.6, gammadot=1e-3, seed=1))
    system.advance_steps(2)
    assert forces.chunk_forces in requested and integrate.advance in requested
    assert requested.index(forces.chunk_forces) < requested.index(integrate.advance)


def test_prefetching_compiles_here_and_changes_no_value():
    """``engine.prefetch`` emits an LLVM instruction numba has no words for:
    it must compile for this host's CPU, for empty, odd and even ranges,
    and leave the array as it was (the step's bits: the tests above)."""
    from engine.prefetch import prefetch_rows

    @numba.njit
    def prefetch_then_sum(array, start, end):
        prefetch_rows(array, start, end)
        return array[start:end].sum()

    rows = np.arange(21.0).reshape(7, 3)
    before = rows.copy()
    for start, end in ((0, 0), (2, 3), (1, 6), (0, 7)):
        assert prefetch_then_sum(rows, start, end) == before[start:end].sum()
    assert np.array_equal(rows, before)
