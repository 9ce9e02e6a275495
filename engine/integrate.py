"""Time integration of the equations of motion (MODEL.md Section 4).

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

Tests: ``tests/test_dynamics.py`` (energy conservation and its ``dt^2``
scaling, momentum and angular momentum conservation, symmetric top).
"""
import numba as nb
import numpy as np
from numba import literally

from .box import advance_offset
from .forces import cross_block_pair_forces, sum_pair_forces
from .neighbours import max_nonaffine_displacement, needs_rebuild
from .rotation import (normalise, quaternion_rate, rotate_by_body_angle,
                       rotate_to_body, rotate_to_lab, symmetry_axis)


@nb.njit(cache=True, parallel=True)
def symmetry_axes(quat, axis):
    """``u_i = R(q_i) e_1`` for every particle."""
    for i in nb.prange(quat.shape[0]):
        ux, uy, uz = symmetry_axis(quat[i])
        axis[i, 0] = ux
        axis[i, 1] = uy
        axis[i, 2] = uz


@nb.njit(cache=True)
def evaluate_forces(pos, vel, omega, quat, axis, semi_major, semi_minor,
                    row_start, partner, first, col_start, col_pair, pair_lam,
                    touching, pair_work, box_length, offset, gammadot, k_e, k_d, mu,
                    tolerance, spheroid, capped, blocks, force, torque):
    """Forces and torques on every particle. Returns solver iterations.

    The particles are cut into ``blocks`` (one per thread; see
    ``engine.forces``): pairs crossing blocks first, in parallel, into
    ``pair_work`` and ``touching``, then each block's totals. The result does
    not depend on ``blocks``.

    ``spheroid`` and ``capped`` are compiled as literals: one machine-code
    variant per combination, with the other branches removed."""
    spheroid, capped = literally(spheroid), literally(capped)
    if spheroid:
        symmetry_axes(quat, axis)
    iterations = 0
    if blocks > 1:
        iterations += cross_block_pair_forces(
            first, partner, pos, vel, omega, axis, semi_major, semi_minor, pair_lam,
            box_length, offset, gammadot, k_e, k_d, mu, tolerance, spheroid, capped,
            blocks, touching, pair_work[0], pair_work[1], pair_work[2])
    iterations += sum_pair_forces(first, partner, row_start, col_start, col_pair, pos, vel,
                                  omega, axis, semi_major, semi_minor, pair_lam,
                                  box_length, offset, gammadot, k_e, k_d, mu, tolerance,
                                  spheroid, capped, blocks, touching, pair_work[0],
                                  pair_work[1], pair_work[2], force, torque)
    return iterations


@nb.njit(cache=True, inline="always")
def body_angular_acceleration(wx, wy, wz, tx, ty, tz, inertia_axial,
                              inertia_transverse):
    """``I^-1 (T~ - w~ x I w~)`` for a symmetric top, all in the body frame."""
    gyro = inertia_transverse - inertia_axial
    return (tx / inertia_axial,
            (ty + gyro * wz * wx) / inertia_transverse,
            (tz - gyro * wx * wy) / inertia_transverse)


@nb.njit(cache=True, inline="always")
def body_frame_start(i, q, omega, torque, inertia_axial, inertia_transverse):
    """Body-frame angular velocity ``w~`` of particle ``i`` and its rate
    from Euler's equations under the lab torque."""
    wx, wy, wz = rotate_to_body(q, omega[i, 0], omega[i, 1], omega[i, 2])
    tx, ty, tz = rotate_to_body(q, torque[i, 0], torque[i, 1], torque[i, 2])
    ax, ay, az = body_angular_acceleration(wx, wy, wz, tx, ty, tz, inertia_axial[i],
                                           inertia_transverse[i])
    return wx, wy, wz, ax, ay, az


@nb.njit(cache=True, inline="always")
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


@nb.njit(cache=True, parallel=True)
def _heun_predict(dt, pos, vel, omega, quat, force, torque, mass, inertia_axial,
                  inertia_transverse, spheroid, pos_p, vel_p, omega_p, quat_p,
                  body_rates):
    """Euler predictor. For spheroids stores, per particle, the body-frame
    angular velocity and its rate and the quaternion rate at the start
    (``body_rates``: 0-2 w~, 3-5 dw~/dt, 6-9 dq/dt)."""
    for i in nb.prange(pos.shape[0]):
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
            predict_spin(i, qp, wx, wy, wz, ax, ay, az, dt, body_rates, omega_p)
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                omega_p[i, d] = omega[i, d] + dt * torque[i, d] * inv_i


@nb.njit(cache=True, parallel=True)
def _heun_correct(dt, pos, vel, omega, quat, force, torque, force_p, torque_p, mass,
                  inertia_axial, inertia_transverse, spheroid, vel_p, quat_p,
                  body_rates):
    """Trapezoidal corrector from the start and predicted derivatives."""
    half = 0.5 * dt
    for i in nb.prange(pos.shape[0]):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            pos[i, d] += half * (vel[i, d] + vel_p[i, d])
            vel[i, d] += half * (force[i, d] + force_p[i, d]) * inv_m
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


@nb.njit(cache=True, parallel=True)
def _verlet_first_half(dt, pos, vel, omega, quat, force, torque, mass, inertia_axial,
                       inertia_transverse, spheroid, vel_p, omega_p, body_rates):
    """Half kick, drift, and the predicted velocities at the end of the step.
    ``vel``/``omega`` become the mid-step values (``body_rates`` 0-2 holds the
    mid-step body-frame angular velocity of spheroids)."""
    half = 0.5 * dt
    for i in nb.prange(pos.shape[0]):
        inv_m = 1.0 / mass[i]
        for d in range(3):
            accel = force[i, d] * inv_m
            vel_p[i, d] = vel[i, d] + dt * accel
            vel[i, d] += half * accel
            pos[i, d] += dt * vel[i, d]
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
            predict_spin(i, q, wx, wy, wz, ax, ay, az, dt, body_rates, omega_p)
        else:
            inv_i = 1.0 / inertia_axial[i]
            for d in range(3):
                alpha = torque[i, d] * inv_i
                omega_p[i, d] = omega[i, d] + dt * alpha
                omega[i, d] += half * alpha


@nb.njit(cache=True, parallel=True)
def _verlet_second_half(dt, vel, omega, quat, force, torque, mass, inertia_axial,
                        inertia_transverse, spheroid, body_rates):
    """Second half kick with the forces at the end of the step."""
    half = 0.5 * dt
    for i in nb.prange(vel.shape[0]):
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


#: Columns of the per-particle scratch array ``body_rates``.
BODY_RATE_COLUMNS = 13


@nb.njit(cache=True)
def advance(max_steps, dt, pos, vel, omega, quat, force, torque, mass, inertia_axial,
            inertia_transverse, semi_major, semi_minor, row_start, partner, first,
            col_start, col_pair, pair_lam, touching, pair_work, particle_work,
            body_rates, build_pos, strain_since_build, skin, rebuild_margin, box_length,
            offset, gammadot, k_e, k_d, mu, tolerance, spheroid, capped, heun, blocks):
    """Advance up to ``max_steps`` steps; stop early once the neighbour list
    must be rebuilt.

    ``force``/``torque`` hold the forces of the last evaluation at the start
    of a step (Heun) or at its end (Verlet, which reuses them as the start of
    the next step).
    ``particle_work`` is scratch of shape ``(5, N, 3)``.

    Returns ``(steps_done, offset, strain_since_build, rebuild_needed,
    solver_iterations)``.

    ``spheroid``, ``capped`` and ``heun`` are compiled as literals, so a
    scene runs a kernel that contains only the effects it calls for;
    ``blocks`` is the number of particle blocks of the force sum (one per
    thread; see ``evaluate_forces``).
    """
    spheroid, capped, heun = literally(spheroid), literally(capped), literally(heun)
    axis = particle_work[0]
    pos_p = particle_work[1]
    vel_p = particle_work[2]
    omega_p = particle_work[3]
    force_p = particle_work[4]
    torque_p = np.empty_like(torque)
    quat_p = np.empty_like(quat)
    largest_reach = 2.0 * semi_major.max()
    iterations = 0
    for step in range(max_steps):
        offset_next = advance_offset(offset, gammadot, box_length, dt)
        if heun:
            iterations += evaluate_forces(pos, vel, omega, quat, axis, semi_major,
                                          semi_minor, row_start, partner, first,
                                          col_start, col_pair, pair_lam, touching,
                                          pair_work, box_length, offset, gammadot, k_e,
                                          k_d, mu, tolerance, spheroid, capped, blocks,
                                          force, torque)
            _heun_predict(dt, pos, vel, omega, quat, force, torque, mass,
                          inertia_axial, inertia_transverse, spheroid, pos_p, vel_p,
                          omega_p, quat_p, body_rates)
            iterations += evaluate_forces(pos_p, vel_p, omega_p, quat_p, axis,
                                          semi_major, semi_minor, row_start, partner,
                                          first, col_start, col_pair, pair_lam,
                                          touching, pair_work, box_length,
                                          offset_next, gammadot, k_e, k_d, mu,
                                          tolerance, spheroid, capped, blocks,
                                          force_p, torque_p)
            _heun_correct(dt, pos, vel, omega, quat, force, torque, force_p, torque_p,
                          mass, inertia_axial, inertia_transverse, spheroid, vel_p,
                          quat_p, body_rates)
        else:
            _verlet_first_half(dt, pos, vel, omega, quat, force, torque, mass,
                               inertia_axial, inertia_transverse, spheroid, vel_p,
                               omega_p, body_rates)
            iterations += evaluate_forces(pos, vel_p, omega_p, quat, axis, semi_major,
                                          semi_minor, row_start, partner, first,
                                          col_start, col_pair, pair_lam, touching,
                                          pair_work, box_length, offset_next, gammadot,
                                          k_e, k_d, mu, tolerance, spheroid, capped,
                                          blocks, force, torque)
            _verlet_second_half(dt, vel, omega, quat, force, torque, mass,
                                inertia_axial, inertia_transverse, spheroid,
                                body_rates)
        offset = offset_next
        strain_since_build += gammadot * dt
        displacement = max_nonaffine_displacement(pos, build_pos, strain_since_build)
        if needs_rebuild(displacement, strain_since_build, largest_reach, skin,
                         rebuild_margin):
            return step + 1, offset, strain_since_build, True, iterations
    return max_steps, offset, strain_since_build, False, iterations
