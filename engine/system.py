"""The Python front end: a ``System`` holds the state of one scene and drives
the compiled kernels.

    >>> from engine import Scene, System
    >>> system = System.create(Scene(N=128, alpha=1.02, phi=0.6, gammadot=1e-3))
    >>> system.advance_strain(0.01)
    >>> system.strain
    0.01...

The state is plain arrays (``pos``, ``vel``, ``omega``, ``quat``, ...); lab
frame throughout, angular velocities included. ``state()`` returns
everything a bit-for-bit continuation needs (neighbour list and warm starts
included), and ``System(scene, state)`` restores it.
"""
import math
import sys
import time

import numba
import numpy as np

from . import barrier, integrate, neighbours, specialise
from .box import wrap_positions
from .forces import (COMPUTED_CROSSING_COSTS, WINDOWED_CROSSING_COSTS, block_plan,
                     elastic_energy)
from .particles import Particles
from .records import (TEAM_TASK_TICKS, TEAM_TASK_WAITED, TEAM_TASK_WORDS, TEAM_WORDS, Bodies,
                      Configuration, PairList, Params, Variant, new_scratch)
from .scene import Scene

#: Fraction of the skin kept in reserve for the predictor's excursion within
#: a step (see ``neighbours.needs_rebuild``).
REBUILD_MARGIN_FRACTION = 0.1

#: A team's cut follows the speeds its threads ran at (``System._follow_team``):
#: a call of at least ``SHARE_MIN_STEPS`` steps moves each block's share of
#: the work ``SHARE_STEP`` of the way to what the call's waits say its
#: thread could do; shares stay within ``SHARE_LIMIT`` times equal; a share
#: that has moved by ``REPLAN_SHARE_CHANGE`` from the one the cut was made
#: with has the cut made anew before the next call (else at the next
#: rebuild). Where the cut falls changes no bit (``forces.block_plan``).
SHARE_MIN_STEPS = 50
SHARE_STEP = 0.25
SHARE_LIMIT = 1.5
REPLAN_SHARE_CHANGE = 0.01

#: Particles from which ``System`` numbers the particles anew along space at
#: every neighbour rebuild of a run (``neighbours.species_order``): below it
#: a step's data fit in a core's L2 cache and the numbering matters little
#: (docs/performance.md, "Numbering anew at rebuilds").
RENUMBER_MIN_N = 4096

#: Particles from which a step on one thread is pipelined over chunks of
#: ``PIPELINE_CHUNK`` consecutive numbers (``integrate``, "The pipelined
#: step"); it pays once a step's data no longer fit in a core's cache, and
#: needs the folded numbering that renumbering brings (docs/performance.md,
#: "Large N").
PIPELINE_MIN_N = RENUMBER_MIN_N
PIPELINE_CHUNK = 512

#: The same for spheroids, whose step is mostly the contact solve: their
#: block step is the faster up to ``N = 16384`` (by about 5 %), the pipelined
#: one from 32768 (by about 13 %; docs/performance.md, "The pipelined step").
SPHEROID_PIPELINE_MIN_N = 32768

#: Particles from which a sphere force pass takes its pairs in windows, the
#: cheap test of every pair first, without a branch (``forces.own_sphere_pairs``):
#: it pays once a partner's data are often out of the core's L2 cache; below,
#: the pass pair by pair is faster (docs/performance.md, "Spheres in windows").
SPHERE_WINDOW_MIN_N = 8192

#: Largest non-affine displacement per step, as a fraction of the smallest
#: semi-axis, before a run is stopped as unstable (see ``_check_stable``).
MAX_STEP_FRACTION = 0.25

#: Arrays and scalars that make up the dynamical state.
STATE_ARRAYS = ("pos", "vel", "omega", "quat", "force", "torque", "row_start",
                "partner", "pair_lam", "build_pos")
STATE_SCALARS = ("step", "offset", "strain_since_build", "strain_start")


def variant_of(scene):
    """The scene's choices as a ``records.Variant``."""
    return Variant(spheroid=not scene.is_sphere, capped=scene.capped,
                   heun=scene.integrator == "heun")


def params_of(scene):
    """The scene's scalars as a ``records.Params``."""
    return Params(dt=scene.dt, box_length=scene.box_length, gammadot=scene.gammadot,
                  k_e=scene.k_e, k_d=scene.k_d, mu=scene.mu,
                  tolerance=scene.contact_tolerance, skin=scene.skin,
                  rebuild_margin=REBUILD_MARGIN_FRACTION * scene.skin)


class InstabilityError(RuntimeError):
    """The integration blew up (one-line message naming the time step)."""


class System:
    """One simulation of a ``Scene``.

    Create a fresh random start with ``System.create(scene)`` or restore a
    saved state with ``System(scene, state)``.
    """

    def __init__(self, scene, state):
        if not isinstance(scene, Scene):
            raise TypeError("System needs a Scene")
        self.scene = scene
        self.particles = Particles.of(scene)
        self.box_length = scene.box_length
        #: The scene's choices (``records.Variant``), decided here once.
        self.variant = variant_of(scene)
        p = self.particles
        self._bodies = Bodies(p.semi_major, p.semi_minor, p.mass, p.inertia_axial,
                              p.inertia_transverse)
        self._params = params_of(scene)
        n = scene.N
        for name, shape in (("pos", (n, 3)), ("vel", (n, 3)), ("omega", (n, 3))):
            arr = np.asarray(state[name], dtype=np.float64)
            if arr.shape != shape:
                raise ValueError(f"state: {name} has shape {arr.shape}, expected {shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"state: {name} contains NaN or Inf")
        self.pos = np.array(state["pos"], dtype=np.float64)
        self.vel = np.array(state["vel"], dtype=np.float64)
        self.omega = np.array(state["omega"], dtype=np.float64)
        if not self.variant.spheroid:
            self.quat = np.zeros((0, 4))
        else:
            quat = np.array(state["quat"], dtype=np.float64)
            if quat.shape != (n, 4):
                raise ValueError(f"state: quat has shape {quat.shape}, expected {(n, 4)}")
            norm = np.linalg.norm(quat, axis=1)[:, None]
            # Normalise only what is not already unit to rounding: a saved
            # state must come back bit for bit.
            self.quat = np.where(np.abs(norm - 1.0) > 1e-12, quat / norm, quat)
        self.step = int(state.get("step", 0))
        self.offset = float(state.get("offset", 0.0))
        self.strain_start = float(state.get("strain_start", 0.0))
        self.solver_iterations = 0
        self.force_evaluations = 0
        #: Neighbour-list rebuilds by this object, and the wall time they took.
        self.neighbour_rebuilds = 0
        self.rebuild_seconds = 0.0
        #: Whether the rebuilds of ``advance_steps`` number the particles anew
        #: along space (``renumber``), and how often that has happened.
        self.renumbers = n >= RENUMBER_MIN_N
        self.renumberings = 0
        #: Whether a step on one thread runs pipelined (``_step_scratch``).
        self.pipelines = n >= (SPHEROID_PIPELINE_MIN_N if self.variant.spheroid
                               else PIPELINE_MIN_N)
        #: Whether a sphere force pass takes its pairs in windows (the same
        #: bits as one by one).
        self.sphere_windows = n >= SPHERE_WINDOW_MIN_N
        #: Whether the steps of a call on several threads run as one team
        #: (``integrate.team_task``), where numba's threading layer lets a
        #: team meet; set false when a team failed to.
        self.teams = barrier.layer_runs_tasks_together()
        #: Blocks of the force sum (``forces.block_plan``): ``None`` for one
        #: per numba thread; a number cuts the sum into that many whatever
        #: the threads, run one after another where there are fewer threads
        #: (what the cut itself costs, ``tests/thread_bench.py``; the same
        #: bits).
        self.blocks = None
        #: Per task of a team (``integrate.team_task``), summed over the
        #: calls since the block count last changed: the counter ticks
        #: (``barrier.cycle_counter``) of the calls and those the task waited
        #: at barriers. Their ratio is the share of a thread's time lost to
        #: waiting; empty before a team ran, zeros where the CPU has no
        #: counter.
        self.team_ticks = np.zeros((0, 2), dtype=np.int64)
        #: Each block's share of the work in a team's cut, as the team's
        #: waits have measured its thread's speed (``_follow_team``); ``None``
        #: for equal shares.
        self.team_shares = None

        # Symmetry axes of the current state, kept by the kernels.
        self._axis = np.zeros((n, 3))
        if "row_start" in state:
            self.row_start = np.array(state["row_start"], dtype=np.int64)
            self.partner = np.array(state["partner"], dtype=np.int64)
            self.pair_lam = np.array(state["pair_lam"], dtype=np.float64)
            self.build_pos = np.array(state["build_pos"], dtype=np.float64)
            self.strain_since_build = float(state["strain_since_build"])
            self._index_pairs()
        else:
            self.row_start = np.zeros(n + 1, dtype=np.int64)
            self.partner = np.zeros(0, dtype=np.int64)
            self.pair_lam = np.zeros(0)
            self.rebuild_neighbours()
        if "force" in state:
            self.force = np.array(state["force"], dtype=np.float64)
            self.torque = np.array(state["torque"], dtype=np.float64)
        else:
            self.force = np.zeros((n, 3))
            self.torque = np.zeros((n, 3))
            self.evaluate_forces()

    # -- construction ------------------------------------------------------------
    @classmethod
    def create(cls, scene, relax=True):
        """A reproducible random start at the scene's density (see
        ``engine.prepare``), with the affine velocity profile."""
        from .prepare import initial_state
        return cls(scene, initial_state(scene, cls, relax_overlaps=relax))

    # -- time --------------------------------------------------------------------
    @property
    def time(self):
        """Time since the start of this system's trajectory, in t0."""
        return self.step * self.scene.dt

    @property
    def strain(self):
        """Accumulated strain ``gamma = gamma_0 + gammadot t``."""
        return self.strain_start + self.scene.gammadot * self.time

    def _configuration(self):
        """The current state as a ``records.Configuration``."""
        return Configuration(self.pos, self.vel, self.omega, self.quat, self._axis,
                             self.force, self.torque, self.offset,
                             self.strain_since_build)

    def _pairs(self, lam=None):
        """The neighbour list as a ``records.PairList`` (with ``lam`` in place
        of the warm starts when given)."""
        return PairList(self._first, self.partner, self.row_start, self._col_start,
                        self._col_pair, self.pair_lam if lam is None else lam,
                        self.build_pos)

    def advance_steps(self, steps):
        """Advance by a number of time steps."""
        variant = self.variant
        remaining = int(steps)
        while remaining > 0:
            arguments = (remaining, self._configuration(), self._pairs(), self._bodies,
                         self._params, self._step_scratch(), variant.spheroid,
                         variant.capped, variant.heun)
            done, self.offset, self.strain_since_build, rebuild, iterations = \
                integrate.step_entry_point(*arguments)(*arguments)
            team = arguments[5].team
            if team.shape[0] > 0 and team[integrate.TEAM_COUNTER] >= 0:
                self._count_team_ticks(team, done)
            elif team.shape[0] > 0:
                # The steps were taken without the team: say so once, and
                # do not try again.
                self.teams = False
                print(f"engine: the {numba.get_num_threads()} threads of a step did not "
                      f"start together (numba threading layer "
                      f"{numba.threading_layer()}); each stage of a step is a parallel "
                      f"loop of its own from now on", file=sys.stderr)
            self.solver_iterations += iterations
            self.force_evaluations += done * (2 if variant.heun else 1)
            self.step += done
            remaining -= done
            self._check_stable()
            if rebuild:
                self.rebuild_neighbours(renumber=self.renumbers)

    def _count_team_ticks(self, team, steps):
        """Add the ticks a team's call of ``steps`` steps left in ``team`` to
        ``team_ticks``, and let the cut follow them (``_follow_team``)."""
        words = team[TEAM_WORDS:].reshape(-1, TEAM_TASK_WORDS)
        ticks = words[:, [TEAM_TASK_TICKS, TEAM_TASK_WAITED]]
        if self.team_ticks.shape != ticks.shape:
            self.team_ticks = np.zeros_like(ticks)
        self.team_ticks += ticks
        if steps >= SHARE_MIN_STEPS:
            self._follow_team(ticks)

    def _follow_team(self, ticks):
        """Move ``team_shares`` towards the speeds at which a team's threads
        ran in one call (``ticks``: per task, the call's counter ticks and
        those it waited), and drop the team's cut if it is now out of date.

        Block ``b`` had share ``s_b`` of the work and its task worked
        ``1 - w_b`` of the call (``w_b`` its waits): it could have done
        ``s_b / (1 - w_b)`` in the time, and the new shares are those,
        normalised, taken ``SHARE_STEP`` of the way. Why: the tasks of a team
        wait for the slowest, and where two threads do not run at one speed
        (two vCPUs on one core, another process on one of them) an equal cut
        leaves the faster waiting; the engine's own model of the work is
        measured on one thread (``forces.WINDOWED_CROSSING_COSTS``)."""
        planned = self._team_plan
        total = ticks[:, 0].astype(float)
        if planned is None or planned.shape[0] != ticks.shape[0] or np.any(total <= 0):
            return  # another cut, or no cycle counter
        # a task that waited nearly all the call counts as having worked 5 %
        worked = np.maximum(1.0 - ticks[:, 1] / total, 0.05)
        could = planned / worked
        start = self.team_shares
        if start is None or start.shape != planned.shape:
            start = planned
        shares = start + SHARE_STEP * (could / could.sum() - start)
        # drawn towards equal shares until within the limits (the sum stays 1)
        equal = 1.0 / shares.shape[0]
        deviation = shares / equal - 1.0
        most = max(1.0, deviation.max() / (SHARE_LIMIT - 1.0),
                   -deviation.min() / (1.0 - 1.0 / SHARE_LIMIT))
        self.team_shares = equal * (1.0 + deviation / most)
        if np.abs(self.team_shares - planned).max() > REPLAN_SHARE_CHANGE:
            self._block_scratch = {key: scratch for key, scratch in
                                   self._block_scratch.items() if scratch.team.shape[0] == 0}
            self._team_plan = None

    def compile_kernels(self):
        """Compile, or load from numba's cache, the kernels ``advance_steps``
        calls (the step, a neighbour rebuild as it makes them), by a rebuild
        and one step of a copy, which is returned: this system is left as
        it is. Before a timed loop, so that its time counts no compilation
        (numba compiles a kernel at its first call)."""
        copy = System(self.scene, self.state())
        copy.rebuild_neighbours(renumber=copy.renumbers)
        copy.advance_steps(1)
        return copy

    def _check_stable(self):
        """Stop with a clear message when the integration has left its
        stability limit: a non-finite state, or particles whose non-affine
        motion per step exceeds a quarter of the smallest semi-axis (then
        collisions are no longer resolved; the bounded contact force lets such
        a run heat up without ever producing NaN)."""
        scene = self.scene
        finite = (np.isfinite(self.pos).all() and np.isfinite(self.vel).all()
                  and np.isfinite(self.omega).all())
        if finite:
            nonaffine = self.vel.copy()
            nonaffine[:, 0] -= scene.gammadot * self.pos[:, 1]
            step_length = scene.dt * np.sqrt((nonaffine ** 2).sum(axis=1).max())
            limit = MAX_STEP_FRACTION * self.particles.semi_minor.min()
        if not finite or step_length > limit:
            what = ("the state became non-finite" if not finite else
                    f"particles move {step_length:.3g} per step (limit {limit:.3g})")
            raise InstabilityError(
                f"numerical instability: {what} by step {self.step} (strain "
                f"{self.strain:.4g}); the time step dt = {scene.dt:g} is too large for "
                f"this scene, reduce it")

    def steps_for_strain(self, strain):
        """Number of steps that covers ``strain`` at this scene's shear rate."""
        if self.scene.gammadot == 0.0:
            raise ValueError("a strain cannot be reached at gammadot = 0")
        return max(1, int(math.ceil(strain / (self.scene.gammadot * self.scene.dt)
                                    - 1e-9)))

    def advance_strain(self, strain):
        """Advance by (at least) a strain ``strain``, a whole number of steps."""
        self.advance_steps(self.steps_for_strain(strain))

    # -- neighbours and forces ---------------------------------------------------
    def rebuild_neighbours(self, renumber=False):
        """Wrap positions into the box and rebuild the Verlet list, carrying the
        warm-start ``lam`` of pairs that stay listed; with ``renumber``,
        number the particles anew along space first (``_renumber``)."""
        started = time.perf_counter()
        scene = self.scene
        wrap_positions(self.pos, self.vel, self.box_length, self.offset, scene.gammadot)
        if renumber:
            self._renumber()
        row_start, partner = neighbours.build_pair_list(
            self.pos, self.particles.semi_major, scene.skin, self.box_length,
            self.offset, False)
        d = self.particles.diameter
        first = np.repeat(np.arange(scene.N), np.diff(row_start))
        default_lam = d[first] / (d[first] + d[partner])
        self.pair_lam = neighbours.carry_over(self.row_start, self.partner,
                                              self.pair_lam, row_start, partner,
                                              default_lam)
        self.row_start, self.partner = row_start, partner
        self.build_pos = self.pos.copy()
        self.strain_since_build = 0.0
        self._index_pairs()
        self.neighbour_rebuilds += 1
        self.rebuild_seconds += time.perf_counter() - started

    def _renumber(self):
        """Number the particles anew along space, keeping each one's parity
        (and so its size: ``neighbours.species_order``). The state arrays and
        the pair list with its warm starts follow; the physics does not
        change, only the order of the sums (and so the last bits). Only
        ``rebuild_neighbours`` calls it: positions wrapped, and the list it
        renumbers is replaced by a new one at once."""
        order = neighbours.species_order(self.pos, self.box_length)
        for name in ("pos", "vel", "omega", "force", "torque", "_axis"):
            setattr(self, name, getattr(self, name)[order])
        if self.variant.spheroid:
            self.quat = self.quat[order]
        self.row_start, self.partner, self.pair_lam = neighbours.renumber_pairs(
            self.row_start, self.partner, self.pair_lam, order)
        self.renumberings += 1

    def _index_pairs(self):
        self._col_start, self._col_pair, self._first = neighbours.transpose_pairs(
            self.row_start, self.partner, self.scene.N)
        # The scratch of a step for this list (records.Scratch), the block
        # plan per thread count, and the shares a team's cut was made with
        # (_follow_team).
        n = self.scene.N
        self._scratch = new_scratch(n, self.partner.shape[0], np.zeros(2, dtype=np.int64),
                                    np.zeros(0, dtype=np.int64), self.variant.spheroid)
        self._block_scratch = {}
        self._team_plan = None

    def _block_count(self):
        """Blocks of the force sum: ``blocks``, or one per numba thread."""
        return min(self.blocks or numba.get_num_threads(), self.scene.N)

    def _thread_scratch(self):
        """The ``records.Scratch`` of a step with the block plan of the force
        sum in ``_block_count()`` blocks (``forces.block_plan``), with a team
        where there is a thread for each block; made once per neighbour
        list."""
        blocks = self._block_count()
        # a team needs a thread for each of its tasks (engine.barrier)
        teamed = 1 < blocks <= numba.get_num_threads() and self.teams
        key = (blocks, self.sphere_windows, teamed)
        scratch = self._block_scratch.get(key)
        if scratch is None:
            # A pass in windows tests the crossing pairs of its rows too; a
            # sphere pass pair by pair computes them itself, in both blocks,
            # so none are left for a crossing pass (forces.block_forces).
            windowed = self.variant.spheroid or self.sphere_windows
            costs = WINDOWED_CROSSING_COSTS if windowed else COMPUTED_CROSSING_COSTS
            shares = np.full(blocks, 1.0 / blocks)
            if teamed and self.team_shares is not None and self.team_shares.shape == (blocks,):
                shares = self.team_shares.copy()
            bounds, crossing = block_plan(self._first, self.partner, self.scene.N, blocks,
                                          costs, shares)
            if teamed:
                self._team_plan = shares
            if not windowed:
                crossing = crossing[:0]
            scratch = self._scratch._replace(
                bounds=bounds, crossing=crossing, sphere_windows=self.sphere_windows,
                block_displacement=np.zeros(blocks),
                team=np.zeros(TEAM_WORDS + TEAM_TASK_WORDS * blocks if teamed else 0,
                              dtype=np.int64))
            self._block_scratch[key] = scratch
        return scratch

    def _step_scratch(self):
        """The ``records.Scratch`` of ``integrate.advance``: on one thread
        from ``PIPELINE_MIN_N`` particles on (spheroids:
        ``SPHEROID_PIPELINE_MIN_N``), the plan of the pipelined step
        (chunks of ``PIPELINE_CHUNK`` numbers, ``lag`` the most chunks by
        which a listed pair's second member lies ahead of its first), else
        the block plan of ``_thread_scratch``. Made once per neighbour
        list."""
        if not self.pipelines or self._block_count() > 1:
            return self._thread_scratch()
        key = ("pipelined", self.sphere_windows)
        scratch = self._block_scratch.get(key)
        if scratch is None:
            n = self.scene.N
            bounds = np.append(np.arange(0, n, PIPELINE_CHUNK), n).astype(np.int64)
            lag = 0
            if self.partner.shape[0] > 0:
                lag = int((self.partner // PIPELINE_CHUNK
                           - self._first // PIPELINE_CHUNK).max())
            scratch = self._scratch._replace(
                bounds=bounds, lag=lag, sphere_windows=self.sphere_windows,
                crossing=np.zeros(0, dtype=np.int64),
                block_displacement=np.zeros(bounds.shape[0] - 1))
            self._block_scratch[key] = scratch
        return scratch

    def evaluate_forces(self):
        """Forces and torques at the current state, into ``force``/``torque``."""
        variant = self.variant
        self.solver_iterations += specialise.call(
            integrate.evaluate_forces, self._pairs(), self._configuration(), self._bodies,
            self._params, self._thread_scratch(), variant.spheroid, variant.capped)
        return self.force, self.torque

    # -- readouts ----------------------------------------------------------------
    @property
    def axis(self):
        """Unit symmetry axes ``u_i`` (lab frame); ``x`` for spheres."""
        if not self.variant.spheroid:
            axis = np.zeros((self.scene.N, 3))
            axis[:, 0] = 1.0
            return axis
        axis = np.empty((self.scene.N, 3))
        integrate.symmetry_axes(self.quat, axis)
        return axis

    def pair_count(self):
        return self.partner.shape[0]

    def elastic_energy(self):
        """Total elastic energy and the number of contacts."""
        config = self._configuration()._replace(axis=self.axis)
        return specialise.call(elastic_energy, self._pairs(self.pair_lam.copy()), config,
                               self._bodies, self._params, self.variant.spheroid)

    def kinetic_energy(self):
        """Translational plus rotational kinetic energy (lab velocities)."""
        p = self.particles
        translational = 0.5 * np.sum(p.mass[:, None] * self.vel ** 2)
        if not self.variant.spheroid:
            rotational = 0.5 * np.sum(p.inertia_axial[:, None] * self.omega ** 2)
        else:
            axis = self.axis
            w_axial = np.einsum("ij,ij->i", self.omega, axis)
            w_perp2 = np.einsum("ij,ij->i", self.omega, self.omega) - w_axial ** 2
            rotational = 0.5 * np.sum(p.inertia_axial * w_axial ** 2
                                      + p.inertia_transverse * w_perp2)
        return translational + rotational

    def state(self):
        """Copies of every array and scalar of the dynamical state."""
        out = {name: np.array(getattr(self, name)) for name in STATE_ARRAYS}
        for name in STATE_SCALARS:
            out[name] = getattr(self, name)
        return out
