"""Time integration of the equations of motion (docs/model.md, section 4).

Translation: ``m dv/dt = F``. Rotation is integrated in the body frame with
Euler's equations for a symmetric top (axis 1 = symmetry axis,
``I2 = I3``)::

    I1 dw~1/dt = T~1
    I2 dw~2/dt = T~2 + (I2 - I1) w~3 w~1
    I2 dw~3/dt = T~3 - (I2 - I1) w~1 w~2

(``T~ - w~ x (I w~)`` written out), with ``dq/dt = q * (0, w~)/2``. Spheres
(isotropic inertia) have no gyroscopic term and carry no orientation; their
angular velocity is integrated directly.

The state arrays hold lab-frame angular velocities ``omega``; the body frame
``w~ = R(q)^T omega`` is used only inside a step.

Two schemes, chosen per scene:

* ``heun``: Heun's predictor–corrector, two force evaluations a step, second
  order for every variable including the velocity-dependent dissipation.
* ``verlet``: velocity Verlet with one force evaluation a step; the
  dissipative force at the new positions uses the predicted velocity
  ``v + dt F/m`` (and likewise for rotation), and orientations advance by the
  exact rotation with the mid-step angular velocity.

On several threads the particles are cut into thread blocks of the force
sum (``engine.forces``): a block's pass finishes the forces of its
particles, and the same task then moves those particles (and updates their
symmetry axes and largest non-affine displacement). All steps of a call run
in one parallel loop, one task per block, whose tasks wait for one another
at a barrier (``engine.barrier``) between the stages that need each other's
results: four a Heun step, three a Verlet step, two for spheres whose blocks
compute their crossing pairs themselves (``team_task``). Without a
team (a threading layer that may run two tasks on one thread) each stage
is a parallel loop of its own: a Heun step is four, Verlet's three.

A large system on one thread instead runs the pipelined step
(``scratch.lag >= 0``): the particles are cut into chunks of consecutive
numbers, and the two halves of a step advance through them together, the
second ``lag`` chunks behind the first, so that each chunk's data are still
in cache when the second half comes to them (docs/performance.md, "Large
N"). It adds every pair term in the same order as the block pass, so both
give the same bits.

Tests: ``tests/test_dynamics.py`` (energy conservation and its ``dt^2``
scaling, momentum and angular momentum conservation, symmetric top, one step
equal to the scheme written out in numpy).
"""
import numba as nb
import numpy as np
from numba import literally

from .barrier import barrier, cycle_counter, rendezvous
from .box import advance_offset
from .forces import (PAIR_RUN, block_forces, chunk_forces, cross_block_pair_forces,
                     crossing_pair_share, sum_pair_forces, zero_totals)
from .jit import kernel
from .neighbours import needs_rebuild, nonaffine_displacement_squared
from .prefetch import prefetch_rows
from .records import (TEAM_COUNTER, TEAM_DEAL, TEAM_REBUILD, TEAM_STEPS, TEAM_TASK_TICKS,
                      TEAM_TASK_WAITED, TEAM_TASK_WORDS, TEAM_WORDS, Configuration)
from .rotation import (normalise, quaternion_rate, rotate_by_body_angle,
                       rotate_to_body, rotate_to_lab, symmetry_axis)
from .specialise import entry_point


@kernel(inline="always")
def set_symmetry_axis(i, q, axis):
    """``axis[i] = R(q) e_1``."""
    ux, uy, uz = symmetry_axis(q)
    axis[i, 0] = ux
    axis[i, 1] = uy
    axis[i, 2] = uz


@kernel(parallel=True)
def symmetry_axes(quat, axis):
    """``u_i = R(q_i) e_1`` for every particle."""
    for i in nb.prange(quat.shape[0]):
        set_symmetry_axis(i, quat[i], axis)


@kernel
def evaluate_forces(pairs, config, bodies, params, scratch, spheroid, capped):
    """Forces and torques on every particle of ``config`` (a
    ``records.Configuration``: into its ``force`` and ``torque``, and for
    spheroids its symmetry axes into ``axis``). Returns solver iterations.

    The particles are cut into the blocks ``scratch.bounds`` (one per
    thread; ``forces.block_plan``): the ``crossing`` pairs first, in
    parallel, then each block's totals. The result does not depend on the
    blocks.

    ``spheroid`` and ``capped`` are compiled as literals: one machine-code
    variant per combination, with the other branches removed."""
    spheroid, capped = literally(spheroid), literally(capped)
    if spheroid:
        symmetry_axes(config.quat, config.axis)
    iterations = 0
    if scratch.crossing.shape[0] > 0:
        iterations += cross_block_pair_forces(pairs, config, bodies, params, scratch,
                                              spheroid, capped)
    iterations += sum_pair_forces(pairs, config, bodies, params, scratch, spheroid,
                                  capped)
    return iterations


@kernel(inline="always")
def body_angular_acceleration(wx, wy, wz, tx, ty, tz, inertia_axial,
                              inertia_transverse):
    """``I^-1 (T~ - w~ x I w~)`` for a symmetric top, all in the body frame."""
    gyro = inertia_transverse - inertia_axial
    return (tx / inertia_axial,
            (ty + gyro * wz * wx) / inertia_transverse,
            (tz - gyro * wx * wy) / inertia_transverse)


@kernel(inline="always")
def body_frame_start(i, q, omega, torque, inertia_axial, inertia_transverse):
    """Body-frame angular velocity ``w~`` of particle ``i`` (orientation
    ``q``) and its rate from Euler's equations under the lab torque. (The
    per-particle helpers take arrays, not records: see
    ``forces.pair_separation``.)"""
    wx, wy, wz = rotate_to_body(q, omega[i, 0], omega[i, 1], omega[i, 2])
    tx, ty, tz = rotate_to_body(q, torque[i, 0], torque[i, 1], torque[i, 2])
    ax, ay, az = body_angular_acceleration(wx, wy, wz, tx, ty, tz, inertia_axial[i],
                                           inertia_transverse[i])
    return wx, wy, wz, ax, ay, az


@kernel(inline="always")
def predict_spin(i, q, spin, spin_rate, dt, spin_end, omega_p):
    """Euler prediction ``w~ + dt dw~/dt`` of the body-frame angular velocity
    (``spin``, rate ``spin_rate``: 3-tuples) at the end of the step (into
    ``spin_end``, ``Scratch.spin_end``) and its lab-frame value at the
    orientation ``q`` (into ``omega_p``)."""
    wx, wy, wz = spin
    ax, ay, az = spin_rate
    px = wx + dt * ax
    py = wy + dt * ay
    pz = wz + dt * az
    spin_end[i, 0] = px
    spin_end[i, 1] = py
    spin_end[i, 2] = pz
    lx, ly, lz = rotate_to_lab(q, px, py, pz)
    omega_p[i, 0] = lx
    omega_p[i, 1] = ly
    omega_p[i, 2] = lz


# -- The stages of a step, each for the particles of block ``block`` -------------
#
# ``now`` is the configuration at the start of the step (updated in place to
# its end); ``predicted`` the second configuration of the step, whose arrays
# are those of ``scratch`` (``advance``); ``scratch.bounds`` the blocks.


@kernel(noinline=True, error_model="numpy")
def heun_predict(block, now, predicted, bodies, params, scratch, spheroid):
    """Euler predictor into ``predicted``. For spheroids stores, per
    particle, the body-frame angular velocity and its rate and the quaternion
    rate at the start (``scratch.spin``, ``spin_rate``, ``quat_rate``), and
    the predicted symmetry axis."""
    pos, vel, omega, quat = now.pos, now.vel, now.omega, now.quat
    force, torque = now.force, now.torque
    pos_p, vel_p, omega_p = predicted.pos, predicted.vel, predicted.omega
    quat_p, axis_p = predicted.quat, predicted.axis
    spin, spin_rate, quat_rate = scratch.spin, scratch.spin_rate, scratch.quat_rate
    spin_end = scratch.spin_end
    mass, inertia_axial, inertia_transverse = (bodies.mass, bodies.inertia_axial,
                                               bodies.inertia_transverse)
    dt = params.dt
    for i in range(np.uint64(scratch.bounds[block]), np.uint64(scratch.bounds[block + 1])):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            pos_p[i, d] = pos[i, d] + dt * vel[i, d]
            vel_p[i, d] = vel[i, d] + dt * force[i, d] * inv_m
        if spheroid:
            q = quat[i]
            wx, wy, wz, ax, ay, az = body_frame_start(i, q, omega, torque, inertia_axial,
                                                      inertia_transverse)
            q0, q1, q2, q3 = quaternion_rate(q, wx, wy, wz)
            spin[i, 0] = wx
            spin[i, 1] = wy
            spin[i, 2] = wz
            spin_rate[i, 0] = ax
            spin_rate[i, 1] = ay
            spin_rate[i, 2] = az
            quat_rate[i, 0] = q0
            quat_rate[i, 1] = q1
            quat_rate[i, 2] = q2
            quat_rate[i, 3] = q3
            qp = quat_p[i]
            qp[0] = q[0] + dt * q0
            qp[1] = q[1] + dt * q1
            qp[2] = q[2] + dt * q2
            qp[3] = q[3] + dt * q3
            normalise(qp)
            set_symmetry_axis(i, qp, axis_p)
            predict_spin(i, qp, (wx, wy, wz), (ax, ay, az), dt, spin_end, omega_p)
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                omega_p[i, d] = omega[i, d] + dt * torque[i, d] * inv_i


@kernel(noinline=True, error_model="numpy")
def heun_correct(block, now, predicted, bodies, params, scratch, build_pos, spheroid):
    """Trapezoidal corrector from the start and predicted derivatives; the
    symmetry axes of the new orientations. Writes the largest squared
    non-affine displacement since the neighbour build (at ``build_pos``;
    ``predicted.strain``: at the end of the step) into
    ``scratch.block_displacement[block]``."""
    pos, vel, omega, quat, axis = now.pos, now.vel, now.omega, now.quat, now.axis
    force, torque = now.force, now.torque
    vel_p, quat_p = predicted.vel, predicted.quat
    force_p, torque_p = predicted.force, predicted.torque
    spin, spin_rate, quat_rate = scratch.spin, scratch.spin_rate, scratch.quat_rate
    spin_end = scratch.spin_end
    mass, inertia_axial, inertia_transverse = (bodies.mass, bodies.inertia_axial,
                                               bodies.inertia_transverse)
    strain_since_build = predicted.strain
    half = 0.5 * params.dt
    largest = 0.0
    for i in range(np.uint64(scratch.bounds[block]), np.uint64(scratch.bounds[block + 1])):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            pos[i, d] += half * (vel[i, d] + vel_p[i, d])
            vel[i, d] += half * (force[i, d] + force_p[i, d]) * inv_m
        largest = max(largest, nonaffine_displacement_squared(i, pos, build_pos,
                                                              strain_since_build))
        if spheroid:
            qp = quat_p[i]
            pwx, pwy, pwz = spin_end[i, 0], spin_end[i, 1], spin_end[i, 2]
            tx, ty, tz = rotate_to_body(qp, torque_p[i, 0], torque_p[i, 1],
                                        torque_p[i, 2])
            ax, ay, az = body_angular_acceleration(pwx, pwy, pwz, tx, ty, tz,
                                                   inertia_axial[i],
                                                   inertia_transverse[i])
            p0, p1, p2, p3 = quaternion_rate(qp, pwx, pwy, pwz)
            q = quat[i]
            q[0] += half * (quat_rate[i, 0] + p0)
            q[1] += half * (quat_rate[i, 1] + p1)
            q[2] += half * (quat_rate[i, 2] + p2)
            q[3] += half * (quat_rate[i, 3] + p3)
            normalise(q)
            set_symmetry_axis(i, q, axis)
            wx = spin[i, 0] + half * (spin_rate[i, 0] + ax)
            wy = spin[i, 1] + half * (spin_rate[i, 1] + ay)
            wz = spin[i, 2] + half * (spin_rate[i, 2] + az)
            lx, ly, lz = rotate_to_lab(q, wx, wy, wz)
            omega[i, 0] = lx
            omega[i, 1] = ly
            omega[i, 2] = lz
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                omega[i, d] += half * (torque[i, d] + torque_p[i, d]) * inv_i
    scratch.block_displacement[block] = largest


@kernel(noinline=True, error_model="numpy")
def verlet_first_half(block, now, predicted, bodies, params, scratch, build_pos,
                      spheroid):
    """Half kick, drift, and the predicted velocities at the end of the step
    (into ``predicted.vel`` and ``predicted.omega``). ``now.vel`` and
    ``now.omega`` become the mid-step values (``scratch.spin`` holds the
    mid-step body-frame angular velocity of spheroids), ``now.axis`` the new
    symmetry axes. Writes the largest squared non-affine displacement since
    the neighbour build (at ``build_pos``; ``predicted.strain``: at the end
    of the step) into ``scratch.block_displacement[block]``."""
    pos, vel, omega, quat, axis = now.pos, now.vel, now.omega, now.quat, now.axis
    force, torque = now.force, now.torque
    vel_p, omega_p = predicted.vel, predicted.omega
    spin, spin_end = scratch.spin, scratch.spin_end
    mass, inertia_axial, inertia_transverse = (bodies.mass, bodies.inertia_axial,
                                               bodies.inertia_transverse)
    strain_since_build = predicted.strain
    dt = params.dt
    half = 0.5 * dt
    largest = 0.0
    for i in range(np.uint64(scratch.bounds[block]), np.uint64(scratch.bounds[block + 1])):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            accel = force[i, d] * inv_m
            vel_p[i, d] = vel[i, d] + dt * accel
            vel[i, d] += half * accel
            pos[i, d] += dt * vel[i, d]
        largest = max(largest, nonaffine_displacement_squared(i, pos, build_pos,
                                                              strain_since_build))
        if spheroid:
            q = quat[i]
            wx, wy, wz, ax, ay, az = body_frame_start(i, q, omega, torque, inertia_axial,
                                                      inertia_transverse)
            hx = wx + half * ax
            hy = wy + half * ay
            hz = wz + half * az
            spin[i, 0] = hx
            spin[i, 1] = hy
            spin[i, 2] = hz
            rotate_by_body_angle(q, dt * hx, dt * hy, dt * hz)
            set_symmetry_axis(i, q, axis)
            predict_spin(i, q, (wx, wy, wz), (ax, ay, az), dt, spin_end, omega_p)
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                alpha = torque[i, d] * inv_i
                omega_p[i, d] = omega[i, d] + dt * alpha
                omega[i, d] += half * alpha
    scratch.block_displacement[block] = largest


@kernel(noinline=True, error_model="numpy")
def verlet_second_half(block, now, bodies, params, scratch, spheroid):
    """Second half kick with the forces at the end of the step (in
    ``now.force`` and ``now.torque``)."""
    vel, omega, quat = now.vel, now.omega, now.quat
    force, torque = now.force, now.torque
    spin, spin_end = scratch.spin, scratch.spin_end
    mass, inertia_axial, inertia_transverse = (bodies.mass, bodies.inertia_axial,
                                               bodies.inertia_transverse)
    half = 0.5 * params.dt
    for i in range(np.uint64(scratch.bounds[block]), np.uint64(scratch.bounds[block + 1])):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            vel[i, d] += half * force[i, d] * inv_m
        if spheroid:
            q = quat[i]
            px, py, pz = spin_end[i, 0], spin_end[i, 1], spin_end[i, 2]
            tx, ty, tz = rotate_to_body(q, torque[i, 0], torque[i, 1], torque[i, 2])
            ax, ay, az = body_angular_acceleration(px, py, pz, tx, ty, tz,
                                                   inertia_axial[i],
                                                   inertia_transverse[i])
            wx = spin[i, 0] + half * ax
            wy = spin[i, 1] + half * ay
            wz = spin[i, 2] + half * az
            lx, ly, lz = rotate_to_lab(q, wx, wy, wz)
            omega[i, 0] = lx
            omega[i, 1] = ly
            omega[i, 2] = lz
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                omega[i, d] += half * torque[i, d] * inv_i


# -- The parallel loops of a step: one task per block -----------------------------
#
# All of them are one kernel, ``_block_pass``, told by ``stage`` which loop to
# run: numba compiles each parallel loop into three libraries of its own (the
# loop body, its gufunc wrapper and the thread launcher), each holding a copy
# of the force pass ``block_forces`` that LLVM optimises and translates to
# machine code anew, so four kernels cost four times that (docs/testing.md,
# "What the fast tier costs"). Choosing the stage costs one branch per block.

#: Heun, first half: each block's forces at the start of the step (``now``),
#: then its predictor (``heun_predict``).
FORCES_THEN_PREDICT = 0
#: Heun, second half: each block's forces at the predicted state, then its
#: corrector (``heun_correct``).
FORCES_THEN_CORRECT = 1
#: Velocity Verlet, first half (``verlet_first_half``).
VERLET_DRIFT = 2
#: Velocity Verlet, second half: each block's forces at the new positions with
#: the predicted velocities (``predicted``), then its second half kick.
FORCES_THEN_KICK = 3
#: Every step of the call as a team (``team_task``), Heun or Verlet.
TEAM_HEUN_STEPS = 4
TEAM_VERLET_STEPS = 5



@kernel(inline="always")
def step_clock(offset, strain_since_build, params):
    """The Lees–Edwards offset and the strain since the neighbour build one
    step later: the team, the loops and the replay after a team all take
    them from here, so all three give the same bits."""
    return (advance_offset(offset, params.gammadot, params.box_length, params.dt),
            strain_since_build + params.gammadot * params.dt)


@kernel(inline="always")
def step_configurations(now, scratch, offset, strain, offset_next, strain_next, heun):
    """The two configurations of a step from ``offset``/``strain`` (the
    arrays of ``now``, a ``records.Configuration``): the start, and the
    second one, whose arrays are ``scratch``'s (Heun: the predicted state)
    or, for Verlet, the new positions with the predicted velocities, the
    forces going into the arrays the next step starts from."""
    start = Configuration(now.pos, now.vel, now.omega, now.quat, now.axis, now.force,
                          now.torque, offset, strain)
    if heun:
        second = Configuration(scratch.pos_p, scratch.vel_p, scratch.omega_p,
                               scratch.quat_p, scratch.axis_p, scratch.force_p,
                               scratch.torque_p, offset_next, strain_next)
    else:
        second = Configuration(now.pos, scratch.vel_p, scratch.omega_p, now.quat, now.axis,
                               now.force, now.torque, offset_next, strain_next)
    return start, second


@kernel(noinline=True, error_model="numpy")
def team_task(task, max_steps, pairs, now, bodies, params, scratch, heun, spheroid,
              capped):
    """Block ``task``'s part of up to ``max_steps`` steps from ``now``, run by
    one task of a team (one per block of ``scratch.bounds``, all at once)
    that meets at a barrier (``engine.barrier``) wherever a stage needs what
    another block wrote: the same stages as the step of parallel loops in
    ``advance``, in the same order, so the same bits. Heun::

        crossing pairs at the start | own pairs, predictor | crossing pairs
        at the predicted state | own pairs, corrector |

    (``|`` a barrier; the crossing passes and the barriers after them only
    where ``scratch.crossing`` lists pairs, not for spheres pair by pair,
    whose blocks compute them in ``block_forces``; the crossing pairs dealt
    to the tasks as they come free, ``forces.crossing_pair_share``). Verlet: ``drift | crossing pairs | own pairs, kick |``. Every task reads
    the blocks' displacements after the barrier that follows their writes,
    and the next write comes after another barrier, so all tasks stop at the
    same step when the list must be rebuilt; the first task writes the steps
    done and the rebuild flag to ``scratch.team``, and each task the counter
    ticks of the call and of its waits at the barriers to words of its own
    (``records.TEAM_TASK_WORDS``). Returns this task's solver iterations
    (0, with the counter poisoned, if the team never met: then no step was
    taken)."""
    team = scratch.team
    tasks = scratch.bounds.shape[0] - 1
    if not rendezvous(team, tasks):
        return 0
    started = cycle_counter()
    waited = 0
    arrivals = tasks
    crossed = scratch.crossing.shape[0] > 0
    # the tickets of one crossing pass (forces.crossing_pair_share): its
    # runs, and one claim past them per task
    tickets_per_pass = (scratch.crossing.shape[0] + PAIR_RUN - 1) // PAIR_RUN + tasks
    tickets = 0
    block_displacement = scratch.block_displacement
    largest_reach = 2.0 * bodies.semi_major.max()
    offset = now.offset
    strain_since_build = now.strain
    iterations = 0
    steps_done = max_steps
    rebuild = False
    for step in range(max_steps):
        offset_next, strain_next = step_clock(offset, strain_since_build, params)
        start, second = step_configurations(now, scratch, offset, strain_since_build,
                                            offset_next, strain_next, heun)
        if heun:
            if crossed:
                iterations += crossing_pair_share(task, tickets, pairs, start, bodies,
                                                  params, scratch, spheroid, capped)
                tickets += tickets_per_pass
                arrivals += tasks
                waited += barrier(team, arrivals)
            iterations += block_forces(task, pairs, start, bodies, params, scratch,
                                       spheroid, capped)
            heun_predict(task, start, second, bodies, params, scratch, spheroid)
            arrivals += tasks
            waited += barrier(team, arrivals)
        else:
            verlet_first_half(task, start, second, bodies, params, scratch,
                              pairs.build_pos, spheroid)
            arrivals += tasks
            waited += barrier(team, arrivals)
            displacement = np.sqrt(block_displacement.max())
        if crossed:
            iterations += crossing_pair_share(task, tickets, pairs, second, bodies,
                                              params, scratch, spheroid, capped)
            tickets += tickets_per_pass
            arrivals += tasks
            waited += barrier(team, arrivals)
        iterations += block_forces(task, pairs, second, bodies, params, scratch, spheroid,
                                   capped)
        if heun:
            heun_correct(task, start, second, bodies, params, scratch, pairs.build_pos,
                         spheroid)
        else:
            verlet_second_half(task, start, bodies, params, scratch, spheroid)
        arrivals += tasks
        waited += barrier(team, arrivals)
        if heun:
            displacement = np.sqrt(block_displacement.max())
        offset = offset_next
        strain_since_build = strain_next
        if needs_rebuild(displacement, strain_since_build, largest_reach, params.skin,
                         params.rebuild_margin):
            steps_done = step + 1
            rebuild = True
            break
    words = TEAM_WORDS + TEAM_TASK_WORDS * np.int64(task)
    team[words + TEAM_TASK_TICKS] = cycle_counter() - started
    team[words + TEAM_TASK_WAITED] = waited
    if task == 0:
        team[TEAM_STEPS] = steps_done
        team[TEAM_REBUILD] = rebuild
    return iterations


@kernel(parallel=True)
def _block_pass(stage, max_steps, pairs, now, predicted, bodies, params, scratch, spheroid,
                capped):
    """One parallel loop of a step (``stage``, above), one task per block of
    ``scratch.bounds``; for a team stage, every step of the call
    (``max_steps`` at most). Returns solver iterations."""
    iterations = 0
    for task in nb.prange(scratch.bounds.shape[0] - 1):
        block = np.uint64(task)  # one compiled callee (see forces.sum_pair_forces)
        if stage >= TEAM_HEUN_STEPS:
            iterations += team_task(block, max_steps, pairs, now, bodies, params, scratch,
                                    stage == TEAM_HEUN_STEPS, spheroid, capped)
        elif stage == VERLET_DRIFT:
            verlet_first_half(block, now, predicted, bodies, params, scratch,
                              pairs.build_pos, spheroid)
        elif stage == FORCES_THEN_PREDICT:
            iterations += block_forces(block, pairs, now, bodies, params, scratch,
                                       spheroid, capped)
            heun_predict(block, now, predicted, bodies, params, scratch, spheroid)
        else:
            iterations += block_forces(block, pairs, predicted, bodies, params, scratch,
                                       spheroid, capped)
            if stage == FORCES_THEN_CORRECT:
                heun_correct(block, now, predicted, bodies, params, scratch,
                             pairs.build_pos, spheroid)
            else:
                verlet_second_half(block, now, bodies, params, scratch, spheroid)
    return iterations


# -- The pipelined step: one thread, chunk by chunk -------------------------------
#
# A pass over the rows of chunk ``c`` adds the terms of its pairs to both
# members, and the partners of the rows of ``c`` lie in chunks ``c .. c +
# lag`` (``lag`` is measured from the pair list: ``System``). So once the
# first pass has done the rows of chunk ``c``, the totals of ``c`` are final
# (every pair touching ``c`` has a first member in a chunk ``<= c``) and ``c``
# can move on; and the second pass over the rows of ``c`` can run as soon as
# chunks ``c .. c + lag`` have moved, i.e. right after the first pass over
# chunk ``c + lag``. The totals of a chunk are set to zero just before the
# first row that reaches it: chunk ``c + lag`` before the rows of ``c``. Both
# passes visit the pairs in increasing order, as the serial block pass does,
# so every total is summed in the same order: the same bits as the block step
# (tests/test_pipelined_step.py). The corrector may overwrite the state of chunk
# ``c`` at once: the first pass reads only partners above the current row,
# which are all ahead of ``c``.


@kernel(inline="always")
def prefetch_chunk(chunk, bounds, config, spheroid):
    """Prefetch what a force pass reads of the particles of chunk ``chunk``
    (of ``bounds``) in ``config``: positions, velocities, angular
    velocities, and for spheroids the symmetry axes."""
    start, end = bounds[chunk], bounds[chunk + 1]
    prefetch_rows(config.pos, start, end)
    prefetch_rows(config.vel, start, end)
    prefetch_rows(config.omega, start, end)
    if spheroid:
        prefetch_rows(config.axis, start, end)


@kernel
def _pipelined_heun_step(pairs, now, predicted, bodies, params, scratch, spheroid,
                         capped):
    """One Heun step over the chunks ``scratch.bounds``: the forces at the
    start and the predictor of chunk ``s``, then the forces at the predicted
    state and the corrector of chunk ``s - lag``. Returns solver
    iterations.

    The first pass reads a particle first as the partner of one up to
    ``lag`` chunks behind it, so the state of chunk ``s + lag`` is
    prefetched before chunk ``s`` is worked on (``engine.prefetch``); the
    second pass finds the predicted state the predictor has just written."""
    force, torque = now.force, now.torque
    force_p, torque_p = predicted.force, predicted.torque
    bounds, lag = scratch.bounds, scratch.lag
    chunks = bounds.shape[0] - 1
    iterations = 0
    for chunk in range(min(lag, chunks)):
        zero_totals(chunk, bounds, force, torque)
        prefetch_chunk(chunk, bounds, now, spheroid)
    for stage in range(chunks + lag):
        if stage < chunks:
            if stage + lag < chunks:
                zero_totals(stage + lag, bounds, force, torque)
                prefetch_chunk(stage + lag, bounds, now, spheroid)
            iterations += chunk_forces(stage, pairs, now, bodies, params, scratch,
                                       spheroid, capped)
            heun_predict(stage, now, predicted, bodies, params, scratch, spheroid)
            # the second pass reaches chunk ``stage`` first from chunk stage - lag
            zero_totals(stage, bounds, force_p, torque_p)
        behind = stage - lag
        if behind >= 0:
            iterations += chunk_forces(behind, pairs, predicted, bodies, params, scratch,
                                       spheroid, capped)
            heun_correct(behind, now, predicted, bodies, params, scratch, pairs.build_pos,
                         spheroid)
    return iterations


@kernel
def _pipelined_verlet_step(pairs, now, predicted, bodies, params, scratch, spheroid,
                           capped):
    """One velocity Verlet step over the chunks ``scratch.bounds``: the
    drift of chunk ``s``, then the forces at the new positions and the
    second half kick of chunk ``s - lag``. ``predicted`` shares the force
    arrays of ``now``, which hold the forces of the last step until the
    drift of each chunk has used them. Returns solver iterations."""
    force, torque = now.force, now.torque
    bounds, lag = scratch.bounds, scratch.lag
    chunks = bounds.shape[0] - 1
    iterations = 0
    for stage in range(chunks + lag):
        if stage < chunks:
            verlet_first_half(stage, now, predicted, bodies, params, scratch,
                              pairs.build_pos, spheroid)
            zero_totals(stage, bounds, force, torque)
        behind = stage - lag
        if behind >= 0:
            iterations += chunk_forces(behind, pairs, predicted, bodies, params, scratch,
                                       spheroid, capped)
            verlet_second_half(behind, now, bodies, params, scratch, spheroid)
    return iterations


@kernel
def advance(max_steps, now, pairs, bodies, params, scratch, spheroid, capped, heun):
    """Advance ``now`` (a ``records.Configuration``) up to ``max_steps``
    steps; stop early once the neighbour list ``pairs`` must be rebuilt.

    ``now.force``/``now.torque`` hold the forces of the last evaluation at
    the start of a step (Heun) or at its end (Verlet, which reuses them as
    the start of the next step). The force sum runs over the blocks
    ``scratch.bounds`` with the ``crossing`` pairs between them
    (``forces.block_plan``; one block per thread); the step's second
    configuration lives in ``scratch`` (``records.Scratch``).

    With ``scratch.lag >= 0`` each step is the pipelined step over the chunks
    ``scratch.bounds`` instead (one thread; see above). With a ``scratch.team``
    (several blocks), all steps of the call are one parallel loop whose
    tasks meet at barriers (``team_task``); if its tasks do not all start
    together, the steps are taken with one parallel loop per stage, as
    without a team, and the counter ``team[TEAM_COUNTER]`` is left negative
    for the caller to see.

    Returns ``(steps_done, offset, strain_since_build, rebuild_needed,
    solver_iterations)``.

    ``spheroid``, ``capped`` and ``heun`` are compiled as literals, so a
    scene runs a kernel that contains only the effects it calls for.
    """
    spheroid, capped, heun = literally(spheroid), literally(capped), literally(heun)
    offset = now.offset
    strain_since_build = now.strain
    block_displacement = scratch.block_displacement
    largest_reach = 2.0 * bodies.semi_major.max()
    iterations = 0
    if spheroid:
        symmetry_axes(now.quat, now.axis)  # later kept up to date by the step
    if scratch.team.shape[0] > 0:
        team = scratch.team
        team[TEAM_COUNTER] = 0
        team[TEAM_DEAL] = 0
        stage = np.int64(TEAM_HEUN_STEPS if heun else TEAM_VERLET_STEPS)
        iterations = _block_pass(stage, max_steps, pairs, now, now, bodies, params, scratch,
                                 spheroid, capped)
        if team[TEAM_COUNTER] >= 0:
            steps_done = team[TEAM_STEPS]
            # the team's own sums, repeated: the same offset and strain bits
            for _ in range(steps_done):
                offset, strain_since_build = step_clock(offset, strain_since_build,
                                                        params)
            return (steps_done, offset, strain_since_build, team[TEAM_REBUILD] != 0,
                    iterations)
        # the team did not meet (no step taken): one parallel loop per stage
    crossed = scratch.crossing.shape[0] > 0
    pipelined = scratch.lag >= 0
    for step in range(max_steps):
        offset_next, strain_next = step_clock(offset, strain_since_build, params)
        start, second = step_configurations(now, scratch, offset, strain_since_build,
                                            offset_next, strain_next, heun)
        # ``heun`` decides the branch before typing (``engine.pruning``), so
        # each variant compiles only its own scheme's step; a stage is passed
        # as an ``int64`` (a constant would be typed as a literal, and
        # ``_block_pass`` compiled once per stage).
        if heun:
            if pipelined:
                iterations += _pipelined_heun_step(pairs, start, second, bodies, params,
                                                   scratch, spheroid, capped)
            else:
                if crossed:
                    iterations += cross_block_pair_forces(pairs, start, bodies, params,
                                                          scratch, spheroid, capped)
                iterations += _block_pass(np.int64(FORCES_THEN_PREDICT), max_steps, pairs,
                                          start, second, bodies, params, scratch, spheroid,
                                          capped)
                if crossed:
                    iterations += cross_block_pair_forces(pairs, second, bodies, params,
                                                          scratch, spheroid, capped)
                iterations += _block_pass(np.int64(FORCES_THEN_CORRECT), max_steps, pairs,
                                          start, second, bodies, params, scratch, spheroid,
                                          capped)
        else:
            if pipelined:
                iterations += _pipelined_verlet_step(pairs, start, second, bodies, params,
                                                     scratch, spheroid, capped)
            else:
                _block_pass(np.int64(VERLET_DRIFT), max_steps, pairs, start, second, bodies,
                            params, scratch, spheroid, capped)
                if crossed:
                    iterations += cross_block_pair_forces(pairs, second, bodies, params,
                                                          scratch, spheroid, capped)
                iterations += _block_pass(np.int64(FORCES_THEN_KICK), max_steps, pairs,
                                          start, second, bodies, params, scratch, spheroid,
                                          capped)
        offset = offset_next
        strain_since_build = strain_next
        displacement = np.sqrt(block_displacement.max())
        if needs_rebuild(displacement, strain_since_build, largest_reach, params.skin,
                         params.rebuild_margin):
            return step + 1, offset, strain_since_build, True, iterations
    return max_steps, offset, strain_since_build, False, iterations


def step_entry_point(max_steps, now, pairs, bodies, params, scratch, spheroid, capped,
                     heun):
    """The compiled variant of ``advance`` for these arguments
    (``specialise.entry_point``), with the per-chunk force pass
    ``forces.chunk_forces`` of the pipelined step loaded first.

    Why: numba links a copy of every callee into the caller's machine code,
    and when a process has loaded the callee on its own before, a call from
    the caller runs that copy instead (the two are one symbol; the first
    defined wins). The copies give the same bits but not the same speed:
    the sphere ``chunk_forces`` inside ``advance`` ran the pipelined step
    1.75x slower (148 against 85 ns per particle-step, ``N = 4096``) than
    its own copy. A process that compiles ``advance`` compiles its callees
    on their own first, so it ran fast, and every later run, loading
    ``advance`` from the cache, ran slow. Loading ``chunk_forces`` first
    makes every process run its own copy (docs/performance.md, "The cache
    and the pipelined step"; ``tests/cache_speed_bench.py`` measures both).
    """
    entry_point(chunk_forces, 0, pairs, now, bodies, params, scratch, spheroid, capped)
    return entry_point(advance, max_steps, now, pairs, bodies, params, scratch, spheroid,
                       capped, heun)
