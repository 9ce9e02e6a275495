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

Each step is a few parallel loops over the thread blocks of the force sum
(``engine.forces``): a block's pass finishes the forces of its particles, and
the same task then moves those particles (and updates their symmetry axes and
largest non-affine displacement), so a Heun step costs two parallel loops, or
four when several threads also need the pairs that cross blocks, instead of
six to eight with one loop per stage. Verlet's step costs two or three.

Tests: ``tests/test_dynamics.py`` (energy conservation and its ``dt^2``
scaling, momentum and angular momentum conservation, symmetric top, one step
equal to the scheme written out in numpy).
"""
import numba as nb
import numpy as np
from numba import literally

from .box import advance_offset
from .forces import block_forces, cross_block_pair_forces, sum_pair_forces
from .jit import kernel
from .neighbours import needs_rebuild, nonaffine_displacement_squared
from .rotation import (normalise, quaternion_rate, rotate_by_body_angle,
                       rotate_to_body, rotate_to_lab, symmetry_axis)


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
def evaluate_forces(pos, vel, omega, quat, axis, semi_major, semi_minor, row_start,
                    partner, first, col_start, col_pair, block_bounds, crossing, pair_lam,
                    touching, candidates, pair_work, box_length, offset, gammadot, k_e,
                    k_d, mu, tolerance, spheroid, capped, force, torque):
    """Forces and torques on every particle (and the symmetry axes into
    ``axis``). Returns solver iterations.

    The particles are cut into the blocks ``block_bounds`` (one per thread;
    ``forces.block_plan``): the ``crossing`` pairs first, in parallel, into
    ``pair_work`` and ``touching``, then each block's totals. The result does
    not depend on the blocks. ``candidates`` is the scratch of the block
    passes' pair screening, or empty for none (``forces.block_forces``).

    ``spheroid`` and ``capped`` are compiled as literals: one machine-code
    variant per combination, with the other branches removed."""
    spheroid, capped = literally(spheroid), literally(capped)
    if spheroid:
        symmetry_axes(quat, axis)
    iterations = 0
    if crossing.shape[0] > 0:
        iterations += cross_block_pair_forces(
            crossing, block_bounds.shape[0] - 1, first, partner, pos, vel, omega, axis,
            semi_major, semi_minor, pair_lam, box_length, offset, gammadot, k_e, k_d, mu,
            tolerance, spheroid, capped, touching, pair_work[0], pair_work[1],
            pair_work[2])
    iterations += sum_pair_forces(block_bounds, first, partner, row_start, col_start,
                                  col_pair, pos, vel, omega, axis, semi_major, semi_minor,
                                  pair_lam, box_length, offset, gammadot, k_e, k_d, mu,
                                  tolerance, spheroid, capped, touching, candidates,
                                  pair_work[0], pair_work[1], pair_work[2], force, torque)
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
    """Body-frame angular velocity ``w~`` of particle ``i`` and its rate
    from Euler's equations under the lab torque."""
    wx, wy, wz = rotate_to_body(q, omega[i, 0], omega[i, 1], omega[i, 2])
    tx, ty, tz = rotate_to_body(q, torque[i, 0], torque[i, 1], torque[i, 2])
    ax, ay, az = body_angular_acceleration(wx, wy, wz, tx, ty, tz, inertia_axial[i],
                                           inertia_transverse[i])
    return wx, wy, wz, ax, ay, az


@kernel(inline="always")
def predict_spin(i, q, wx, wy, wz, ax, ay, az, dt, body_rates, omega_p):
    """Euler prediction ``w~ + dt dw~/dt`` of the body-frame angular velocity
    at the end of the step (kept in ``body_rates`` 10-12) and its lab-frame
    value at the orientation ``q`` (into ``omega_p``)."""
    px = wx + dt * ax
    py = wy + dt * ay
    pz = wz + dt * az
    body_rates[i, 10] = px
    body_rates[i, 11] = py
    body_rates[i, 12] = pz
    lx, ly, lz = rotate_to_lab(q, px, py, pz)
    omega_p[i, 0] = lx
    omega_p[i, 1] = ly
    omega_p[i, 2] = lz


# -- The stages of a step, each for the particles start .. end - 1 --------------


@kernel
def heun_predict(start, end, dt, pos, vel, omega, quat, force, torque, mass,
                 inertia_axial, inertia_transverse, spheroid, pos_p, vel_p, omega_p,
                 quat_p, axis_p, body_rates):
    """Euler predictor. For spheroids stores, per particle, the body-frame
    angular velocity and its rate and the quaternion rate at the start
    (``body_rates``: 0-2 w~, 3-5 dw~/dt, 6-9 dq/dt), and the predicted
    symmetry axis."""
    for i in range(start, end):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            pos_p[i, d] = pos[i, d] + dt * vel[i, d]
            vel_p[i, d] = vel[i, d] + dt * force[i, d] * inv_m
        if spheroid:
            q = quat[i]
            wx, wy, wz, ax, ay, az = body_frame_start(i, q, omega, torque, inertia_axial,
                                                      inertia_transverse)
            q0, q1, q2, q3 = quaternion_rate(q, wx, wy, wz)
            body_rates[i, 0] = wx
            body_rates[i, 1] = wy
            body_rates[i, 2] = wz
            body_rates[i, 3] = ax
            body_rates[i, 4] = ay
            body_rates[i, 5] = az
            body_rates[i, 6] = q0
            body_rates[i, 7] = q1
            body_rates[i, 8] = q2
            body_rates[i, 9] = q3
            qp = quat_p[i]
            qp[0] = q[0] + dt * q0
            qp[1] = q[1] + dt * q1
            qp[2] = q[2] + dt * q2
            qp[3] = q[3] + dt * q3
            normalise(qp)
            set_symmetry_axis(i, qp, axis_p)
            predict_spin(i, qp, wx, wy, wz, ax, ay, az, dt, body_rates, omega_p)
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                omega_p[i, d] = omega[i, d] + dt * torque[i, d] * inv_i


@kernel
def heun_correct(start, end, dt, pos, vel, omega, quat, axis, force, torque, force_p,
                 torque_p, mass, inertia_axial, inertia_transverse, spheroid, vel_p,
                 quat_p, body_rates, build_pos, strain_since_build):
    """Trapezoidal corrector from the start and predicted derivatives; the
    symmetry axes of the new orientations. Returns the largest squared
    non-affine displacement since the neighbour build
    (``strain_since_build``: at the end of the step)."""
    half = 0.5 * dt
    largest = 0.0
    for i in range(start, end):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            pos[i, d] += half * (vel[i, d] + vel_p[i, d])
            vel[i, d] += half * (force[i, d] + force_p[i, d]) * inv_m
        largest = max(largest, nonaffine_displacement_squared(i, pos, build_pos,
                                                              strain_since_build))
        if spheroid:
            qp = quat_p[i]
            pwx, pwy, pwz = body_rates[i, 10], body_rates[i, 11], body_rates[i, 12]
            tx, ty, tz = rotate_to_body(qp, torque_p[i, 0], torque_p[i, 1],
                                        torque_p[i, 2])
            ax, ay, az = body_angular_acceleration(pwx, pwy, pwz, tx, ty, tz,
                                                   inertia_axial[i],
                                                   inertia_transverse[i])
            p0, p1, p2, p3 = quaternion_rate(qp, pwx, pwy, pwz)
            q = quat[i]
            q[0] += half * (body_rates[i, 6] + p0)
            q[1] += half * (body_rates[i, 7] + p1)
            q[2] += half * (body_rates[i, 8] + p2)
            q[3] += half * (body_rates[i, 9] + p3)
            normalise(q)
            set_symmetry_axis(i, q, axis)
            wx = body_rates[i, 0] + half * (body_rates[i, 3] + ax)
            wy = body_rates[i, 1] + half * (body_rates[i, 4] + ay)
            wz = body_rates[i, 2] + half * (body_rates[i, 5] + az)
            lx, ly, lz = rotate_to_lab(q, wx, wy, wz)
            omega[i, 0] = lx
            omega[i, 1] = ly
            omega[i, 2] = lz
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                omega[i, d] += half * (torque[i, d] + torque_p[i, d]) * inv_i
    return largest


@kernel
def verlet_first_half(start, end, dt, pos, vel, omega, quat, axis, force, torque, mass,
                      inertia_axial, inertia_transverse, spheroid, vel_p, omega_p,
                      body_rates, build_pos, strain_since_build):
    """Half kick, drift, and the predicted velocities at the end of the step.
    ``vel``/``omega`` become the mid-step values (``body_rates`` 0-2 holds the
    mid-step body-frame angular velocity of spheroids), ``axis`` the new
    symmetry axes. Returns the largest squared non-affine displacement since
    the neighbour build (``strain_since_build``: at the end of the step)."""
    half = 0.5 * dt
    largest = 0.0
    for i in range(start, end):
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
            body_rates[i, 0] = hx
            body_rates[i, 1] = hy
            body_rates[i, 2] = hz
            rotate_by_body_angle(q, dt * hx, dt * hy, dt * hz)
            set_symmetry_axis(i, q, axis)
            predict_spin(i, q, wx, wy, wz, ax, ay, az, dt, body_rates, omega_p)
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                alpha = torque[i, d] * inv_i
                omega_p[i, d] = omega[i, d] + dt * alpha
                omega[i, d] += half * alpha
    return largest


@kernel
def verlet_second_half(start, end, dt, vel, omega, quat, force, torque, mass,
                       inertia_axial, inertia_transverse, spheroid, body_rates):
    """Second half kick with the forces at the end of the step."""
    half = 0.5 * dt
    for i in range(start, end):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            vel[i, d] += half * force[i, d] * inv_m
        if spheroid:
            q = quat[i]
            px, py, pz = body_rates[i, 10], body_rates[i, 11], body_rates[i, 12]
            tx, ty, tz = rotate_to_body(q, torque[i, 0], torque[i, 1], torque[i, 2])
            ax, ay, az = body_angular_acceleration(px, py, pz, tx, ty, tz,
                                                   inertia_axial[i],
                                                   inertia_transverse[i])
            wx = body_rates[i, 0] + half * ax
            wy = body_rates[i, 1] + half * ay
            wz = body_rates[i, 2] + half * az
            lx, ly, lz = rotate_to_lab(q, wx, wy, wz)
            omega[i, 0] = lx
            omega[i, 1] = ly
            omega[i, 2] = lz
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                omega[i, d] += half * torque[i, d] * inv_i


# -- The parallel loops of a step: one task per block -----------------------------


@kernel(parallel=True)
def _forces_then_predict(block_bounds, first, partner, row_start, col_start, col_pair,
                         semi_major, semi_minor, pair_lam, box_length, offset, gammadot,
                         k_e, k_d, mu, tolerance, spheroid, capped, touching, candidates,
                         pair_work, dt, pos, vel, omega, quat, axis, force, torque, mass,
                         inertia_axial, inertia_transverse, pos_p, vel_p, omega_p, quat_p,
                         axis_p, body_rates):
    """Heun, first half: each block's forces at the start of the step, then
    its predictor. Returns solver iterations."""
    iterations = 0
    for block in nb.prange(block_bounds.shape[0] - 1):
        start, end = block_bounds[block], block_bounds[block + 1]
        iterations += block_forces(block, block_bounds, first, partner, row_start,
                                   col_start, col_pair, pos, vel, omega, axis, semi_major,
                                   semi_minor, pair_lam, box_length, offset, gammadot,
                                   k_e, k_d, mu, tolerance, spheroid, capped, touching,
                                   candidates, pair_work[0], pair_work[1], pair_work[2],
                                   force, torque)
        heun_predict(start, end, dt, pos, vel, omega, quat, force, torque, mass,
                     inertia_axial, inertia_transverse, spheroid, pos_p, vel_p, omega_p,
                     quat_p, axis_p, body_rates)
    return iterations


@kernel(parallel=True)
def _forces_then_correct(block_bounds, first, partner, row_start, col_start, col_pair,
                         semi_major, semi_minor, pair_lam, box_length, offset, gammadot,
                         k_e, k_d, mu, tolerance, spheroid, capped, touching, candidates,
                         pair_work, dt, pos, vel, omega, quat, axis, force, torque, mass,
                         inertia_axial, inertia_transverse, pos_p, vel_p, omega_p, quat_p,
                         axis_p, force_p, torque_p, body_rates, build_pos,
                         strain_since_build, block_displacement):
    """Heun, second half: each block's forces at the predicted state, then
    its corrector; ``block_displacement`` gets each block's largest squared
    non-affine displacement. Returns solver iterations."""
    iterations = 0
    for block in nb.prange(block_bounds.shape[0] - 1):
        start, end = block_bounds[block], block_bounds[block + 1]
        iterations += block_forces(block, block_bounds, first, partner, row_start,
                                   col_start, col_pair, pos_p, vel_p, omega_p, axis_p,
                                   semi_major, semi_minor, pair_lam, box_length, offset,
                                   gammadot, k_e, k_d, mu, tolerance, spheroid, capped,
                                   touching, candidates, pair_work[0], pair_work[1],
                                   pair_work[2], force_p, torque_p)
        block_displacement[block] = heun_correct(
            start, end, dt, pos, vel, omega, quat, axis, force, torque, force_p, torque_p,
            mass, inertia_axial, inertia_transverse, spheroid, vel_p, quat_p, body_rates,
            build_pos, strain_since_build)
    return iterations


@kernel(parallel=True)
def _verlet_drift(block_bounds, dt, pos, vel, omega, quat, axis, force, torque, mass,
                  inertia_axial, inertia_transverse, spheroid, vel_p, omega_p, body_rates,
                  build_pos, strain_since_build, block_displacement):
    """Velocity Verlet, first half, block by block (``verlet_first_half``)."""
    for block in nb.prange(block_bounds.shape[0] - 1):
        block_displacement[block] = verlet_first_half(
            block_bounds[block], block_bounds[block + 1], dt, pos, vel, omega, quat, axis,
            force, torque, mass, inertia_axial, inertia_transverse, spheroid, vel_p,
            omega_p, body_rates, build_pos, strain_since_build)


@kernel(parallel=True)
def _forces_then_kick(block_bounds, first, partner, row_start, col_start, col_pair,
                      semi_major, semi_minor, pair_lam, box_length, offset, gammadot,
                      k_e, k_d, mu, tolerance, spheroid, capped, touching, candidates,
                      pair_work, dt, pos, vel, omega, quat, axis, force, torque, mass,
                      inertia_axial, inertia_transverse, vel_p, omega_p, body_rates):
    """Velocity Verlet, second half: each block's forces at the new positions
    (with the predicted velocities), then its second half kick."""
    iterations = 0
    for block in nb.prange(block_bounds.shape[0] - 1):
        start, end = block_bounds[block], block_bounds[block + 1]
        iterations += block_forces(block, block_bounds, first, partner, row_start,
                                   col_start, col_pair, pos, vel_p, omega_p, axis,
                                   semi_major, semi_minor, pair_lam, box_length, offset,
                                   gammadot, k_e, k_d, mu, tolerance, spheroid, capped,
                                   touching, candidates, pair_work[0], pair_work[1],
                                   pair_work[2], force, torque)
        verlet_second_half(start, end, dt, vel, omega, quat, force, torque, mass,
                           inertia_axial, inertia_transverse, spheroid, body_rates)
    return iterations


#: Columns of the per-particle scratch array ``body_rates``.
BODY_RATE_COLUMNS = 13


@kernel
def advance(max_steps, dt, pos, vel, omega, quat, force, torque, mass, inertia_axial,
            inertia_transverse, semi_major, semi_minor, row_start, partner, first,
            col_start, col_pair, block_bounds, crossing, pair_lam, touching, candidates,
            pair_work, particle_work, body_rates, build_pos, strain_since_build, skin,
            rebuild_margin, box_length, offset, gammadot, k_e, k_d, mu, tolerance,
            spheroid, capped, heun):
    """Advance up to ``max_steps`` steps; stop early once the neighbour list
    must be rebuilt.

    ``force``/``torque`` hold the forces of the last evaluation at the start
    of a step (Heun) or at its end (Verlet, which reuses them as the start of
    the next step).
    ``particle_work`` is scratch of shape ``(6, N, 3)``. The force sum runs
    over the blocks ``block_bounds`` with the ``crossing`` pairs between them
    (``forces.block_plan``; one block per thread); ``candidates`` as in
    ``evaluate_forces``.

    Returns ``(steps_done, offset, strain_since_build, rebuild_needed,
    solver_iterations)``.

    ``spheroid``, ``capped`` and ``heun`` are compiled as literals, so a
    scene runs a kernel that contains only the effects it calls for.
    """
    spheroid, capped, heun = literally(spheroid), literally(capped), literally(heun)
    axis = particle_work[0]
    pos_p = particle_work[1]
    vel_p = particle_work[2]
    omega_p = particle_work[3]
    force_p = particle_work[4]
    axis_p = particle_work[5]
    torque_p = np.empty_like(torque)
    quat_p = np.empty_like(quat)
    block_displacement = np.zeros(block_bounds.shape[0] - 1)
    largest_reach = 2.0 * semi_major.max()
    iterations = 0
    if spheroid:
        symmetry_axes(quat, axis)  # later kept up to date by the step
    blocks = block_bounds.shape[0] - 1
    crossed = crossing.shape[0] > 0
    for step in range(max_steps):
        offset_next = advance_offset(offset, gammadot, box_length, dt)
        strain_next = strain_since_build + gammadot * dt
        if heun:
            if crossed:
                iterations += cross_block_pair_forces(
                    crossing, blocks, first, partner, pos, vel, omega, axis, semi_major,
                    semi_minor, pair_lam, box_length, offset, gammadot, k_e, k_d, mu,
                    tolerance, spheroid, capped, touching, pair_work[0], pair_work[1],
                    pair_work[2])
            iterations += _forces_then_predict(
                block_bounds, first, partner, row_start, col_start, col_pair, semi_major,
                semi_minor, pair_lam, box_length, offset, gammadot, k_e, k_d, mu,
                tolerance, spheroid, capped, touching, candidates, pair_work, dt, pos,
                vel, omega, quat, axis, force, torque, mass, inertia_axial,
                inertia_transverse, pos_p, vel_p, omega_p, quat_p, axis_p, body_rates)
            if crossed:
                iterations += cross_block_pair_forces(
                    crossing, blocks, first, partner, pos_p, vel_p, omega_p, axis_p,
                    semi_major, semi_minor, pair_lam, box_length, offset_next, gammadot,
                    k_e, k_d, mu, tolerance, spheroid, capped, touching, pair_work[0],
                    pair_work[1], pair_work[2])
            iterations += _forces_then_correct(
                block_bounds, first, partner, row_start, col_start, col_pair, semi_major,
                semi_minor, pair_lam, box_length, offset_next, gammadot, k_e, k_d, mu,
                tolerance, spheroid, capped, touching, candidates, pair_work, dt, pos,
                vel, omega, quat, axis, force, torque, mass, inertia_axial,
                inertia_transverse, pos_p, vel_p, omega_p, quat_p, axis_p, force_p,
                torque_p, body_rates, build_pos, strain_next, block_displacement)
        else:
            _verlet_drift(block_bounds, dt, pos, vel, omega, quat, axis, force, torque,
                          mass, inertia_axial, inertia_transverse, spheroid, vel_p,
                          omega_p, body_rates, build_pos, strain_next,
                          block_displacement)
            if crossed:
                iterations += cross_block_pair_forces(
                    crossing, blocks, first, partner, pos, vel_p, omega_p, axis, semi_major,
                    semi_minor, pair_lam, box_length, offset_next, gammadot, k_e, k_d,
                    mu, tolerance, spheroid, capped, touching, pair_work[0],
                    pair_work[1], pair_work[2])
            iterations += _forces_then_kick(
                block_bounds, first, partner, row_start, col_start, col_pair, semi_major,
                semi_minor, pair_lam, box_length, offset_next, gammadot, k_e, k_d, mu,
                tolerance, spheroid, capped, touching, candidates, pair_work, dt, pos,
                vel, omega, quat, axis, force, torque, mass, inertia_axial,
                inertia_transverse, vel_p, omega_p, body_rates)
        offset = offset_next
        strain_since_build = strain_next
        displacement = np.sqrt(block_displacement.max())
        if needs_rebuild(displacement, strain_since_build, largest_reach, skin,
                         rebuild_margin):
            return step + 1, offset, strain_since_build, True, iterations
    return max_steps, offset, strain_since_build, False, iterations
