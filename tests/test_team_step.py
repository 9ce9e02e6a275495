"""A step on several threads as one team (``integrate.team_task``): the same
bits as one thread and as one parallel loop per stage, and a team that
cannot meet falls back to the loops without losing a step."""
import platform

import numba
import numpy as np
import pytest

from engine import Scene, System

SPHERES = Scene(N=128, alpha=1.0, phi=0.62, gammadot=1e-2, dt=0.05)
SPHEROIDS = Scene(N=128, alpha=1.5, phi=0.62, gammadot=1e-2, dt=0.05)
STATE_NAMES = ("pos", "vel", "omega", "quat", "force", "torque", "pair_lam")

needs_two_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                                       reason="numba has one thread here")


def _run(scene, steps, threads, teams):
    """A run of ``steps`` on ``threads``; with whether its steps had a team."""
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        system = System.create(scene)
        system.teams = teams
        system.advance_steps(steps)
        return system, system._step_scratch().team.shape[0] > 0
    finally:
        numba.set_num_threads(previous)


def _assert_same(one, other):
    for name in STATE_NAMES:
        assert np.array_equal(getattr(one, name), getattr(other, name)), name
    for name in ("step", "offset", "strain_since_build", "solver_iterations",
                 "neighbour_rebuilds"):
        assert getattr(one, name) == getattr(other, name), name


@needs_two_threads
@pytest.mark.parametrize("scene", [SPHERES, SPHEROIDS.replace(mu=0.1),
                                   SPHERES.replace(integrator="verlet"),
                                   SPHEROIDS.replace(integrator="verlet")],
                         ids=["spheres", "capped spheroids", "verlet spheres",
                              "verlet spheroids"])
def test_a_team_takes_the_steps_of_one_thread_bit_for_bit(scene):
    """Two threads as a team, two threads with a parallel loop per stage and
    one thread: the same state, warm starts, offset, solver iterations and
    rebuilds (several, so the team's stop for a rebuild is covered)."""
    one, one_teamed = _run(scene, 300, 1, teams=True)
    team, teamed = _run(scene, 300, 2, teams=True)
    loops, loops_teamed = _run(scene, 300, 2, teams=False)
    assert teamed and team.teams and not one_teamed and not loops_teamed
    assert one.neighbour_rebuilds > 2
    _assert_same(one, team)
    _assert_same(one, loops)


@needs_two_threads
def test_a_team_that_cannot_meet_takes_its_steps_without_the_team(monkeypatch, capsys):
    """A team of two blocks on one thread: its first task waits for the
    second, which can start only after it, so the rendezvous gives up
    (``barrier.RENDEZVOUS_PATIENCE``), and the call takes its steps with one
    parallel loop per stage: the same bits as a run without a team. The
    system says so once and stops trying."""
    reference, _ = _run(SPHERES, 300, 1, teams=False)
    system = System.create(SPHERES)
    system.teams = True
    # Every call of this system gets the plan of two threads with a team
    # (until it gives teams up), on one thread.
    monkeypatch.setattr(system, "_thread_scratch", lambda: _two_block_team(system)
                        if system.teams else System._thread_scratch(system))
    assert system._step_scratch().team.shape[0] > 0
    assert system._step_scratch().bounds.shape[0] == 3
    system.advance_steps(300)
    assert not system.teams
    assert capsys.readouterr().err.count("did not start together") == 1
    assert reference.neighbour_rebuilds > 2
    _assert_same(reference, system)


def _two_block_team(system):
    """The block plan of two threads with a team, whatever numba's thread
    count now."""
    previous = numba.get_num_threads()
    numba.set_num_threads(2)
    try:
        return System._thread_scratch(system)
    finally:
        numba.set_num_threads(previous)


@needs_two_threads
def test_a_team_counts_the_time_of_its_tasks_and_of_their_waits():
    """Each task of a team leaves the counter ticks of a call and of its
    waits at the barriers; ``System.team_ticks`` sums them per task. A
    wait is part of the call, and on x86-64 (a time-stamp counter) both
    are positive over 300 steps; where the CPU has none they read 0."""
    team, teamed = _run(SPHEROIDS, 300, 2, teams=True)
    assert teamed
    ticks = team.team_ticks
    assert ticks.shape == (2, 2)
    assert np.all(ticks[:, 1] >= 0) and np.all(ticks[:, 1] <= ticks[:, 0])
    if platform.machine() in ("x86_64", "AMD64"):
        assert np.all(ticks[:, 0] > 0)
    loops, _ = _run(SPHEROIDS, 300, 2, teams=False)
    assert loops.team_ticks.shape == (0, 2)


@pytest.mark.parametrize("scene", [SPHERES, SPHEROIDS], ids=["spheres", "spheroids"])
def test_more_blocks_than_threads_run_one_after_another_with_the_same_bits(scene):
    """``System.blocks = 2`` on one thread: the force sum cut in two blocks,
    run in turn without a team (no thread for a second task), the same bits
    as one block (what ``tests/thread_bench.py`` times as the cost of the
    cut)."""
    one, _ = _run(scene, 200, 1, teams=True)
    previous = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        cut = System.create(scene)
        cut.blocks = 2
        cut.advance_steps(200)
        scratch = cut._step_scratch()
    finally:
        numba.set_num_threads(previous)
    assert scratch.bounds.shape[0] == 3 and scratch.team.shape[0] == 0
    _assert_same(one, cut)


def test_a_team_cut_follows_the_speeds_its_threads_ran_at():
    """``System._follow_team``: a task that waited a fifth of a call while
    the other never waited ran on the faster thread, so its block's share
    of the work moves ``SHARE_STEP`` of the way to what it could have
    done, ``0.5 / 0.8`` against ``0.5`` normalised; the team's cut is
    dropped to be made anew. Within ``SHARE_LIMIT`` of equal however long
    one thread waits, and without a cycle counter (ticks 0) nothing moves."""
    from engine.system import SHARE_LIMIT, SHARE_STEP
    system = System.create(SPHEROIDS)
    system._team_plan = np.array([0.5, 0.5])
    system._follow_team(np.array([[1000, 200], [1000, 0]]))
    could = np.array([0.5 / 0.8, 0.5]) / (0.5 / 0.8 + 0.5)
    np.testing.assert_allclose(system.team_shares, 0.5 + SHARE_STEP * (could - 0.5))
    assert system._team_plan is None
    for _ in range(20):
        system._team_plan = system.team_shares.copy()
        system._follow_team(np.array([[1000, 990], [1000, 0]]))
    assert system.team_shares[1] == pytest.approx(0.5 / SHARE_LIMIT)
    assert system.team_shares.sum() == pytest.approx(1.0)
    before = system.team_shares.copy()
    system._team_plan = before.copy()
    system._follow_team(np.array([[0, 0], [0, 0]]))
    assert np.array_equal(system.team_shares, before)


@needs_two_threads
def test_a_team_cuts_by_the_shares_it_has_measured():
    """With ``team_shares`` of 0.6 and 0.4 a team's first block holds more
    particles than with equal shares; the steps keep the bits of one thread
    (the cut changes no bit)."""
    previous = numba.get_num_threads()
    numba.set_num_threads(2)
    try:
        system = System.create(SPHEROIDS)
        equal = system._thread_scratch().bounds[1]
        system.team_shares = np.array([0.6, 0.4])
        system._block_scratch = {}
        assert system._thread_scratch().bounds[1] > equal
        system.advance_steps(100)
    finally:
        numba.set_num_threads(previous)
    one, _ = _run(SPHEROIDS, 100, 1, teams=True)
    _assert_same(one, system)
