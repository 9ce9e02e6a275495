"""The engine's data as named records: what the compiled kernels take.

Each record is a ``collections.namedtuple`` of arrays and scalars. numba
types one as a (heterogeneous) named tuple: passing it costs what passing its
fields costs, and ``record.field`` is resolved when the kernel is compiled.
Kernels take a handful of records instead of dozens of arrays, and a field
can no longer be passed in the wrong place (the three orders the pair-list
arrays used to come in are one record now). Units: lengths in ``d_s`` (the
sphere diameter), times in ``t0``, forces in ``k_e / d_s`` (docs/model.md).
``N`` is the number of particles, ``P`` the number of listed pairs.

Kernels unpack the records they take before their loops: a field read inside
a loop costs an atomic reference count per array and iteration, so the
helpers called per pair or per particle take arrays (docs/engine.md).

What is *not* a record: the scene's flags (``spheroid``, ``capped``, ``heun``,
the measured groups). numba removes the branches of a flag only when the flag
is a literal argument of the kernel (``numba.literally``); a flag read from a
record field is a value known at run time, and both branches would be
compiled (checked with numba 0.68). The flags are decided once, in
``Variant`` (built by ``System``), and passed as literal arguments
(``engine.specialise``). See docs/engine.md.
"""
from collections import namedtuple

import numpy as np

#: Per-particle constants of a scene, each of shape ``(N,)``: ``semi_major``
#: and ``semi_minor`` (the semi-axes a along the symmetry axis and b across,
#: in d_s; ``a = b`` for spheres), ``mass`` (units of the sphere's mass) and
#: the principal moments of inertia ``inertia_axial`` (about the symmetry
#: axis, ``I1``) and ``inertia_transverse`` (``I2 = I3``).
Bodies = namedtuple("Bodies", "semi_major semi_minor mass inertia_axial "
                              "inertia_transverse")

#: Scalars of a scene (float64): time step ``dt`` (t0), cubic box edge
#: ``box_length`` (d_s), shear rate ``gammadot`` (1/t0), elastic and
#: dissipative constants ``k_e`` and ``k_d``, the friction-like cap ``mu``
#: (``inf``: none), the contact solver's ``tolerance``, the Verlet ``skin``
#: (d_s) and the ``rebuild_margin`` kept of it (``neighbours.needs_rebuild``).
Params = namedtuple("Params", "dt box_length gammadot k_e k_d mu tolerance skin "
                              "rebuild_margin")

#: The Verlet list, in the one field order every kernel uses. Pair ``k``
#: joins ``first[k] < partner[k]`` (int64, shape ``(P,)``), listed by first
#: member: particle ``i``'s row is ``row_start[i] .. row_start[i+1] - 1``
#: (shape ``(N + 1,)``). The transpose: the pairs in which ``p`` is the
#: second member are ``col_pair[col_start[p] .. col_start[p+1] - 1]``
#: (ascending). ``lam`` (float64, ``(P,)``) is each pair's warm start of the
#: contact solver, updated by the force pass (measurements pass a copy);
#: ``build_pos`` (``(N, 3)``) the positions the list was built at.
PairList = namedtuple("PairList", "first partner row_start col_start col_pair lam "
                                  "build_pos")

#: The particles at one instant and the totals of the force pass at it. All
#: float64, lab frame: ``pos``, ``vel``, ``omega``, ``axis`` (unit symmetry
#: axes), ``force`` and ``torque`` of shape ``(N, 3)``; ``quat`` ``(N, 4)``
#: (``(0, 4)`` for spheres); ``offset`` the Lees–Edwards image offset (d_s)
#: and ``strain`` the strain since the neighbour build, at that instant. A
#: step works on two: the state now and the predicted one (Heun) or the one
#: with predicted velocities (Verlet), which differ in these arrays and in
#: ``offset``, so that one call of the force pass serves both.
Configuration = namedtuple("Configuration", "pos vel omega quat axis force torque "
                                            "offset strain")

#: All scratch of a step, named. The force pass (``engine.forces``): the
#: particles cut into blocks ``bounds[b] .. bounds[b+1] - 1`` (one per
#: thread, int64 ``(blocks + 1,)``), or, when ``lag >= 0``, into the chunks
#: of the pipelined step (one thread: ``engine.integrate``, whose second pass
#: over chunk ``c`` follows its first pass over chunk ``c + lag``; ``lag`` is
#: -1 for blocks), ``sphere_windows`` (bool: a sphere pass takes its pairs in
#: windows, ``forces.own_sphere_pairs``, not one by one), the ``crossing``
#: pairs between blocks (int64, ascending), ``touching`` (bool ``(P,)``: the
#: crossing pair is in contact), the stored terms of the crossing pairs, each
#: ``(P, 3)``: ``pair_force`` (on ``first``), ``pair_torque_i`` and
#: ``pair_torque_j``; and ``block_displacement`` (``(blocks,)``: each
#: block's largest squared non-affine displacement). The integrator
#: (``engine.integrate``): the arrays of the second configuration of a step,
#: ``pos_p``, ``vel_p``, ``omega_p``, ``axis_p``, ``force_p``, ``torque_p``
#: (``(N, 3)``) and ``quat_p`` (shape of ``quat``), and per spheroid, body
#: frame (empty for spheres): ``spin`` (``(N, 3)``) the angular velocity
#: ``w~`` at the start (Heun) or at mid-step (Verlet), ``spin_rate``
#: ``dw~/dt`` at the start, ``quat_rate`` (``(N, 4)``) ``dq/dt`` at the start
#: (Heun), ``spin_end`` the Euler prediction of ``w~`` at the end of the step.
#: ``team`` (int64 ``(TEAM_WORDS + TEAM_TASK_WORDS * blocks,)``, or empty):
#: when not empty, the blocks' tasks run the steps of a call as one team
#: that meets at barriers (``engine.barrier``; ``integrate.team_task``),
#: with its counter and results here.
Scratch = namedtuple(
    "Scratch", "bounds lag sphere_windows crossing touching pair_force "
               "pair_torque_i pair_torque_j block_displacement pos_p vel_p "
               "omega_p quat_p axis_p force_p torque_p spin spin_rate quat_rate "
               "spin_end team")

#: Words of ``Scratch.team``: the barrier counter alone in the first cache
#: line (``TEAM_COUNTER``; negative after a team failed to meet), then,
#: written by the first task at the end, the steps done and whether the list
#: must be rebuilt (``integrate.team_task``), and the counter from which the
#: tasks take runs of crossing pairs (``forces.crossing_pair_share``).
TEAM_WORDS = 16
TEAM_COUNTER = 0
TEAM_STEPS = 8
TEAM_REBUILD = 9
TEAM_DEAL = 10
#: Then one cache line per task, written by that task at the end of a call:
#: the counter ticks (``barrier.cycle_counter``) of the whole call and those
#: it waited at barriers.
TEAM_TASK_WORDS = 8
TEAM_TASK_TICKS = 0
TEAM_TASK_WAITED = 1


def new_scratch(n, pair_count, bounds, crossing, spheroid):
    """Zeroed ``Scratch`` for ``n`` particles and ``pair_count`` listed
    pairs, the block plan ``(bounds, crossing)`` (``forces.block_plan``;
    ``lag = -1``; pairs one by one), body rates only for a ``spheroid``
    scene."""
    bodies = n if spheroid else 0
    return Scratch(
        bounds=bounds, lag=-1, sphere_windows=False, crossing=crossing,
        touching=np.zeros(pair_count, dtype=np.bool_),
        pair_force=np.zeros((pair_count, 3)), pair_torque_i=np.zeros((pair_count, 3)),
        pair_torque_j=np.zeros((pair_count, 3)),
        block_displacement=np.zeros(bounds.shape[0] - 1),
        pos_p=np.zeros((n, 3)), vel_p=np.zeros((n, 3)), omega_p=np.zeros((n, 3)),
        quat_p=np.zeros((bodies, 4)), axis_p=np.zeros((n, 3)), force_p=np.zeros((n, 3)),
        torque_p=np.zeros((n, 3)), spin=np.zeros((bodies, 3)),
        spin_rate=np.zeros((bodies, 3)), quat_rate=np.zeros((bodies, 4)),
        spin_end=np.zeros((bodies, 3)), team=np.zeros(0, dtype=np.int64))


#: The scratch of one window of spheroid pairs (``forces.solve_pair_window``,
#: made by ``forces.new_pair_window``): ``columns`` (float64, ``(rows, W)``:
#: one column a pair that may touch, the rows ``contact.WINDOW_*`` and its
#: image count), ``result`` (float64 ``(8 W,)``) and ``outcome`` (int64
#: ``(W,)``) of ``contact.spheroid_contact_window``, ``solve`` (int64
#: ``(W,)``: the listed pair of each column) and ``visit`` (int64 ``(W,)``:
#: the pairs a pass adds, in order). ``W`` is ``forces.PAIR_WINDOW``.
PairWindow = namedtuple("PairWindow", "columns result outcome solve visit")


#: The scene's choices, made once (``System``): ``spheroid`` (Perram–Wertheim
#: contact, orientations integrated) or spheres, ``capped`` (``mu`` finite),
#: ``heun`` (else velocity Verlet).
Variant = namedtuple("Variant", "spheroid capped heun")
