"""The wall-time plan: how long a set of runs takes on a cluster, beside how
much CPU time it costs.

Runs depend on one another: a run starts from the steady state of the run at
the next higher rate (``plan.runs.chain_parent``), and a run at a determined
phi_J waits for the scan that determines it. However many cores there are,
the runs on the longest such path run one after another; that is the
**critical path**

    T_cp = max over paths  sum_{runs r on the path}  t_r,
    t_r  = C_r / s(n_r),

with ``C_r`` the run's CPU seconds on one thread and ``s(n_r)`` the measured
speed-up of its ``n_r`` threads (a run split into segments runs them one
after another, so segments do not shorten it). With ``P`` cores and
``W = sum_r n_r t_r`` core-seconds of work, no schedule beats
``max(T_cp, W / P)``, and a greedy one (each free core takes any ready run)
finishes within ``W / P + T_cp`` (Graham's bound for list scheduling; exact
for one-thread runs, an estimate for runs of several threads). Queue waits
are not counted.

Tests: tests/test_plan.py (a chain, a fork, a join, the bounds).
"""
import math
from dataclasses import dataclass

DAY = 86400.0


def finish_times(nodes, prerequisites, wall_seconds):
    """Earliest finish of every node when each starts as soon as all its
    prerequisites have finished: ``{node: (finish, previous)}``, with
    ``previous`` the prerequisite that finished last (None for a start).

    ``prerequisites(node)`` may name nodes outside ``nodes``; they are
    included. A cycle is an error."""
    done, active = {}, set()

    def visit(node):
        # Iterative depth-first order, so a long chain needs no deep recursion.
        stack = [(node, False)]
        while stack:
            current, expanded = stack.pop()
            if current in done:
                continue
            before = list(prerequisites(current))
            if not expanded:
                if current in active:
                    raise ValueError(f"the runs depend on one another in a cycle at {current}")
                active.add(current)
                stack.append((current, True))
                stack.extend((p, False) for p in before if p not in done)
                continue
            active.discard(current)
            start, previous = 0.0, None
            for p in before:
                if done[p][0] > start:
                    start, previous = done[p][0], p
            done[current] = (start + wall_seconds(current), previous)

    for node in nodes:
        visit(node)
    return done


@dataclass(frozen=True)
class CriticalPath:
    """The longest path of dependent runs: its length and its runs (first
    run first)."""

    seconds: float
    runs: tuple

    @property
    def days(self):
        return self.seconds / DAY


def critical_path(nodes, prerequisites, wall_seconds):
    """The critical path of ``nodes`` (see the module's docstring)."""
    done = finish_times(nodes, prerequisites, wall_seconds)
    if not done:
        return CriticalPath(0.0, ())
    last = max(done, key=lambda n: (done[n][0], str(n)))
    path, node = [], last
    while node is not None:
        path.append(node)
        node = done[node][1]
    return CriticalPath(done[last][0], tuple(reversed(path)))


def makespan_bounds(core_seconds, critical_seconds, cores):
    """``(lower, upper)`` seconds to finish ``core_seconds`` of work with
    critical path ``critical_seconds`` on ``cores`` cores: no schedule is
    faster than the lower bound, a greedy one is no slower than the upper."""
    if cores < 1:
        raise ValueError(f"cores = {cores}: at least one core")
    spread = core_seconds / cores
    return max(critical_seconds, spread), spread + critical_seconds


def threads_for(one_thread_seconds, speedup, most=1, from_seconds=math.inf):
    """How many threads a run asks for: one, unless it is expected to take
    more than ``from_seconds`` on one thread (the long runs, which make up
    the critical path); then the count of at most ``most`` whose measured
    ``speedup(n)`` (None: not measured) gives the shortest wall time, if
    that is faster than one thread."""
    if one_thread_seconds <= from_seconds:
        return 1
    best, best_speedup = 1, 1.0
    for n in range(2, int(most) + 1):
        s = speedup(n)
        if s is not None and s > best_speedup:
            best, best_speedup = n, s
    return best


#: The replica counts the estimate tries for a wall-time target.
REPLICA_CANDIDATES = (1, 2, 4, 8, 16)


def least_replicas(evaluate, target_seconds, candidates=REPLICA_CANDIDATES):
    """The fewest replicas whose plan finishes within ``target_seconds``.

    ``evaluate(K)`` gives ``(core_seconds, critical_seconds)`` of the plan
    with K replicas a scene, each producing ``1/K`` of the ensemble's strain.
    More replicas shorten every run by its share of the production but add
    a warm-up each, so the CPU time grows with K,

        C(K) ~ sum_r (K w_r + s_r) / v_r,    T_cp(K) ~ max_paths sum_r (w_r + s_r / K) / v_r

    (``w_r``, ``s_r`` the run's warm-up and production strain in steps,
    ``v_r`` its speed): the fewest K that meets the target costs least.
    ``T_cp`` cannot fall below the warm-ups of its path, so a target under
    that floor is met by no K. Candidates are tried in increasing order, and
    the search stops at the first that meets the target.

    Returns ``(K or None, [(K, core_seconds, critical_seconds), ...])``.
    """
    tried = []
    for count in sorted(candidates):
        core, critical = evaluate(count)
        tried.append((count, core, critical))
        if critical <= target_seconds:
            return count, tried
    return None, tried
