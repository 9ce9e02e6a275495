"""Time integration (engine/integrate.py; docs/model.md, sections 1, 2 and 4).

Conservation laws and convergence orders of the two integrators:

* energy (no dissipation, no shear): the Heun error over a fixed time is
  second order in ``dt``; Verlet's shrinks likewise;
* momentum (no shear): conserved to roundoff, with and without dissipation;
* angular momentum of an isolated cluster: the pair forces and torques
  conserve it exactly (checked at the force level, to roundoff); the
  integrators conserve it up to their truncation error (see the tests);
* torque-free symmetric top: the analytic precession;
* unit quaternions after a sheared spheroid run.

Systems are small and shared between tests (module-scoped fixtures) to keep
the numba compilation and the run time down.
"""
import numpy as np
import pytest

from engine import Scene, System
from engine.rotation import random_quaternions

#: Dense relaxed starts: spheres and spheroids below jamming.
DENSE = dict(N=128, phi=0.6, gammadot=0.0, k_d=0.0, seed=2)
ALPHAS = (1.0, 1.5)


# -- helpers -------------------------------------------------------------------------
def total_energy(system):
    return system.kinetic_energy() + system.elastic_energy()[0]


def momentum(system):
    return np.sum(system.particles.mass[:, None] * system.vel, axis=0)


def spin(system):
    """Lab-frame spin angular momenta ``R I R^T w = I1 (w.u) u + I2 (w - (w.u) u)``
    (isotropic for spheres, where ``I1 = I2``)."""
    p = system.particles
    u = system.axis
    w_axial = np.einsum("ij,ij->i", system.omega, u)[:, None]
    return (p.inertia_axial[:, None] * w_axial * u
            + p.inertia_transverse[:, None] * (system.omega - w_axial * u))


def angular_momentum(system):
    """Total angular momentum about the origin: orbital ``sum m r x v`` plus spin
    (valid while no particle is wrapped, i.e. the cluster stays inside)."""
    orbital = np.sum(system.particles.mass[:, None] * np.cross(system.pos, system.vel),
                     axis=0)
    return orbital + np.sum(spin(system), axis=0)


def copy_state(state):
    return {name: np.array(value) for name, value in state.items()}


def rotation_matrices(quat):
    """``R(q)`` for unit quaternions ``(w, x, y, z)``: columns are the body axes
    in the lab frame (column 0 = symmetry axis)."""
    w, x, y, z = quat.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], axis=1)


def rotate_about(vectors, axes, angles):
    """Rodrigues: rotate each vector about its unit axis by its angle."""
    cos, sin = np.cos(angles)[:, None], np.sin(angles)[:, None]
    along = np.einsum("ij,ij->i", axes, vectors)[:, None]
    return vectors * cos + np.cross(axes, vectors) * sin + axes * along * (1 - cos)


# -- fixtures -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def dense_starts():
    """Relaxed dense states (``System.create`` at ``gammadot = 0``) with random
    velocities and angular velocities of modest size (0.1), so that contacts
    form and break. One per aspect ratio; created on first use."""
    cache = {}

    def get(alpha):
        if alpha not in cache:
            scene = Scene(alpha=alpha, **DENSE)
            state = System.create(scene).state()
            rng = np.random.default_rng(17)
            start = {"pos": state["pos"], "quat": state["quat"],
                     "vel": rng.normal(scale=0.1, size=(scene.N, 3)),
                     "omega": rng.normal(scale=0.1, size=(scene.N, 3))}
            cache[alpha] = (scene, start)
        return cache[alpha]
    return get


def energy_errors(scene, start, dts, duration=4.0, sample_every=0.2):
    """RMS of ``E(t) - E(0)`` over samples every ``sample_every`` in
    ``(0, duration]`` for each time step; also the contact counts seen."""
    errors, contacts = [], set()
    for dt in dts:
        system = System(scene.replace(dt=dt), copy_state(start))
        energy0 = total_energy(system)
        steps = int(round(sample_every / dt))
        samples = []
        for _ in range(int(round(duration / sample_every))):
            system.advance_steps(steps)
            samples.append(total_energy(system) - energy0)
            contacts.add(system.elastic_energy()[1])
        errors.append(np.sqrt(np.mean(np.square(samples))))
    return np.array(errors), energy0, contacts


# -- energy ---------------------------------------------------------------------------
@pytest.mark.parametrize("alpha", ALPHAS)
def test_heun_energy_error_is_second_order(dense_starts, alpha):
    """Without dissipation or shear the total (kinetic + elastic) energy is
    conserved up to the integration error, which is second order: halving dt
    divides the RMS energy error over t in (0, 4] by about 4.

    The dt are small enough for the asymptotic regime and the interval short
    enough that the trajectories for different dt stay close (not
    chaotically apart). Contacts opening and closing inside a step add
    O(dt^2) terms whose prefactor depends on where in the step they fall;
    this scatters single ratios (measured 3.4-5.0 over eight seeds at these
    dt; at dt >= 0.01 they scattered from 1.8 to 6.5), hence the band."""
    scene, start = dense_starts(alpha)
    dts = (0.005, 0.0025, 0.00125)
    errors, energy0, contacts = energy_errors(scene.replace(integrator="heun"), start,
                                              dts)
    ratios = errors[:-1] / errors[1:]
    assert len(contacts) > 5, "contacts must form and break"
    assert errors[0] < 1e-5 * energy0          # measured 0.7-1.2e-6
    assert errors[-1] > 1e-11 * energy0, "the error must be well above roundoff"
    assert np.all((ratios > 3.0) & (ratios < 5.5)), (errors, ratios)


@pytest.mark.parametrize("alpha", ALPHAS)
def test_verlet_energy_error_shrinks_with_dt(dense_starts, alpha):
    """The single-evaluation Verlet scheme also conserves the energy up to an
    error that shrinks about like dt^2 (its dissipative force uses a predicted
    velocity, irrelevant here with k_d = 0)."""
    scene, start = dense_starts(alpha)
    dts = (0.01, 0.005, 0.0025)
    errors, energy0, _ = energy_errors(scene.replace(integrator="verlet"), start, dts)
    ratios = errors[:-1] / errors[1:]
    assert errors[0] < 1e-5 * energy0          # measured ~1e-6
    assert np.all(ratios > 2.5), (errors, ratios)
    assert 3.0 < np.sqrt(ratios[0] * ratios[1]) < 5.5, (errors, ratios)


# -- momentum -------------------------------------------------------------------------
@pytest.mark.parametrize("integrator", ["heun", "verlet"])
@pytest.mark.parametrize("k_d", [0.0, 0.5])
@pytest.mark.parametrize("alpha", ALPHAS)
def test_momentum_is_conserved_without_shear(dense_starts, alpha, k_d, integrator):
    """Without shear the total momentum is conserved to roundoff, with and
    without dissipation: the pair forces are equal and opposite."""
    scene, start = dense_starts(alpha)
    system = System(scene.replace(k_d=k_d, integrator=integrator, dt=0.02),
                    copy_state(start))
    momentum0 = momentum(system)
    scale = np.sum(system.particles.mass * np.linalg.norm(system.vel, axis=1))
    kinetic0 = system.kinetic_energy()
    for _ in range(4):
        system.advance_steps(100)
        assert np.all(np.abs(momentum(system) - momentum0) < 1e-12 * scale)
    assert np.linalg.norm(momentum0) > 0.01 * scale     # a non-trivial test
    if k_d > 0:
        assert system.kinetic_energy() < 0.9 * kinetic0  # dissipation acted


# -- angular momentum -----------------------------------------------------------------
def cluster_start(scene, seed=5):
    """Eight particles in a compact, overlapping 2x2x2 cluster at the centre of
    a big box, moving inwards with random spins: contacts form and break."""
    box = scene.box_length
    rng = np.random.default_rng(seed)
    grid = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    pos = 0.5 * box + 1.05 * (grid - 0.5) + rng.normal(scale=0.05, size=(8, 3))
    vel = -0.1 * (pos - 0.5 * box) + rng.normal(scale=0.05, size=(8, 3))
    return {"pos": pos, "vel": vel, "omega": rng.normal(scale=0.3, size=(8, 3)),
            "quat": random_quaternions(rng, 8)}


CLUSTER = dict(N=8, phi=0.0005, gammadot=0.0, k_d=0.5)     # L = 25


def run_cluster(alpha, integrator, dt, duration=20.0):
    """Relative change of the total angular momentum over ``duration``."""
    scene = Scene(alpha=alpha, integrator=integrator, dt=dt, **CLUSTER)
    system = System(scene, cluster_start(scene))
    assert system.elastic_energy()[1] >= 8
    start = angular_momentum(system)
    system.advance_steps(int(round(duration / dt)))
    box = system.box_length
    assert np.all((system.pos > 0.25 * box) & (system.pos < 0.75 * box))
    return np.linalg.norm(angular_momentum(system) - start) / np.linalg.norm(start)


@pytest.mark.parametrize("alpha", [1.0, 1.8])
def test_pair_forces_exert_no_net_torque(alpha):
    """At any state of an isolated cluster (with dissipation), the contact
    forces and torques satisfy ``sum F_i = 0`` and
    ``sum (r_i x F_i + T_i) = 0`` to roundoff: the source of momentum and
    angular momentum conservation."""
    scene = Scene(alpha=alpha, integrator="heun", dt=0.02, **CLUSTER)
    system = System(scene, cluster_start(scene))
    for _ in range(5):
        force, torque = system.evaluate_forces()
        moment = np.cross(system.pos, force)
        scale = np.sum(np.linalg.norm(moment, axis=1)) + np.sum(
            np.linalg.norm(torque, axis=1))
        assert scale > 0.1
        assert np.all(np.abs(force.sum(axis=0)) < 1e-14 * scale)
        assert np.all(np.abs((moment + torque).sum(axis=0)) < 1e-14 * scale)
        system.advance_steps(50)


def test_verlet_conserves_angular_momentum_of_spheres_to_roundoff():
    """Velocity Verlet conserves the angular momentum of an isolated sphere
    cluster exactly in exact arithmetic (each kick has no net torque, each
    drift keeps ``r x v``), so to roundoff over 1000 steps with contacts and
    dissipation."""
    assert run_cluster(1.0, "verlet", 0.02) < 1e-12


def test_heun_angular_momentum_error_of_spheres_is_third_order():
    """Heun does not conserve angular momentum exactly: one step changes it by
    ``dt^3/4 sum_i F_i x F'_i / m_i`` (``F'`` at the predicted state), so the
    error over a fixed time is O(dt^3): halving dt divides it by about 8.
    (Measured: relative error 2e-9 at dt = 0.01, ratios 8.1-8.2.)"""
    errors = np.array([run_cluster(1.0, "heun", dt) for dt in (0.02, 0.01, 0.005)])
    ratios = errors[:-1] / errors[1:]
    assert errors[0] < 1e-7
    assert np.all((ratios > 6.5) & (ratios < 10.0)), (errors, ratios)


@pytest.mark.parametrize("integrator", ["heun", "verlet"])
def test_spheroid_cluster_angular_momentum_error_is_second_order(integrator):
    """For spheroids the rigid-body rotation (body-frame Euler equations with
    quaternions) is integrated to second order only, so the angular momentum
    error of an isolated cluster is O(dt^2): halving dt divides it by about 4.
    (The forces themselves conserve it: see test_pair_forces_exert_no_net_torque.)"""
    errors = np.array([run_cluster(1.8, integrator, dt) for dt in (0.02, 0.01, 0.005)])
    ratios = errors[:-1] / errors[1:]
    assert errors[1] < 1e-6
    assert np.all((ratios > 3.0) & (ratios < 5.5)), (errors, ratios)


# -- torque-free symmetric top --------------------------------------------------------
TOP = dict(N=8, alpha=2.0, phi=0.001, gammadot=0.0)     # L = 19.9, no contacts


def top_start(scene, seed=3):
    """Eight spheroids far apart (2x2x2 grid of spacing L/2), at rest, with
    random orientations and angular velocities of size ~1 with large
    components across the symmetry axis."""
    box = scene.box_length
    rng = np.random.default_rng(seed)
    grid = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    quat = random_quaternions(rng, 8)
    axis = rotation_matrices(quat)[:, :, 0]
    omega = rng.normal(size=(8, 3))
    omega += (0.6 - np.einsum("ij,ij->i", omega, axis))[:, None] * axis  # w1 = 0.6
    return {"pos": box * (0.25 + 0.5 * grid), "vel": np.zeros((8, 3)),
            "omega": omega, "quat": quat}


def top_errors(dt, duration):
    """Largest deviation from the analytic torque-free motion after
    ``duration``: of the symmetry axis ``u``, of the body-frame angular
    velocity ``(w1, w2, w3)``, and of the angular momentum (relative)."""
    scene = Scene(dt=dt, integrator="heun", **TOP)
    start = top_start(scene)
    system = System(scene, start)
    p = system.particles
    i1, i2 = p.inertia_axial, p.inertia_transverse
    u0 = system.axis
    body0 = np.einsum("nji,nj->ni", rotation_matrices(system.quat), system.omega)
    momentum0 = spin(system)
    system.advance_steps(int(round(duration / dt)))
    assert system.elastic_energy()[1] == 0

    # lab frame: u precesses about the constant L at the rate |L| / I2
    size = np.linalg.norm(momentum0, axis=1)
    u_exact = rotate_about(u0, momentum0 / size[:, None], size / i2 * duration)
    # body frame: w1 constant, (w2, w3) turn at the rate Omega = (I2 - I1)/I2 w1
    rate = (i2 - i1) / i2 * body0[:, 0]
    c, s = np.cos(rate * duration), np.sin(rate * duration)
    body_exact = np.stack([body0[:, 0], c * body0[:, 1] + s * body0[:, 2],
                           c * body0[:, 2] - s * body0[:, 1]], axis=1)
    body = np.einsum("nji,nj->ni", rotation_matrices(system.quat), system.omega)
    turns = np.min(size / i2 * duration) / (2 * np.pi)
    return (np.max(np.linalg.norm(system.axis - u_exact, axis=1)),
            np.max(np.abs(body - body_exact)),
            np.max(np.linalg.norm(spin(system) - momentum0, axis=1) / size),
            np.max(np.abs(body[:, 0] - body0[:, 0])), turns)


def test_torque_free_symmetric_top_precesses_as_analytic():
    """A torque-free symmetric top (Heun): its angular momentum is constant,
    its axis precesses about it at ``|L|/I2``, in the body frame ``w1`` is
    constant (to roundoff) and ``(w2, w3)`` rotate at ``(I2 - I1)/I2 w1``.
    After many precession turns the deviations from the analytic motion fall
    like dt^2."""
    duration = 60.0
    results = np.array([top_errors(dt, duration) for dt in (0.02, 0.01, 0.005)])
    axis_errors, body_errors, momentum_errors, w1_errors, turns = results.T
    assert turns[0] > 5
    # w1 is carried exactly by the scheme; only roundoff (~1 ulp a step) adds up
    steps = duration / np.array([0.02, 0.01, 0.005])
    assert np.all(w1_errors < 10 * np.finfo(float).eps * steps)
    # at dt = 0.01 measured: axis 1.6e-3, body rates 8.9e-5, |L| 3.0e-5 (relative)
    assert axis_errors[1] < 4e-3 and body_errors[1] < 2.5e-4 and momentum_errors[1] < 1e-4
    for errors in (axis_errors, body_errors, momentum_errors):
        ratios = errors[:-1] / errors[1:]
        assert np.all((ratios > 3.5) & (ratios < 4.5)), (errors, ratios)


# -- quaternions under shear ----------------------------------------------------------
@pytest.mark.parametrize("integrator", ["heun", "verlet"])
def test_quaternions_stay_normalised_under_shear(dense_starts, integrator):
    """After a sheared dense spheroid run (strain 0.5 at gammadot = 0.01, with
    dissipation) the orientations are unit quaternions to roundoff and no
    state array holds NaN or Inf."""
    scene, start = dense_starts(1.5)
    sheared = scene.replace(gammadot=1e-2, k_d=0.5, dt=0.05, integrator=integrator)
    state = copy_state(start)
    state["vel"][:, 0] += sheared.gammadot * state["pos"][:, 1]
    state["omega"][:, 2] -= 0.5 * sheared.gammadot
    system = System(sheared, state)
    system.advance_strain(0.5)
    for name in ("pos", "vel", "omega", "quat", "force", "torque"):
        assert np.all(np.isfinite(getattr(system, name))), name
    norms = np.linalg.norm(system.quat, axis=1)
    assert np.max(np.abs(norms - 1.0)) < 1e-12
    assert system.elastic_energy()[1] > 0


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("integrator", ["heun", "verlet"])
def test_one_step_is_the_scheme_written_out(integrator, threads):
    """One sheared step of ``advance`` (whose parallel loops compute each
    block's forces and then move its particles) equals the scheme written out
    in numpy around separate force evaluations, for spheres (where the
    rotational update is ``omega += dt T / I``)."""
    import numba

    from engine.box import advance_offset

    scene = Scene(N=128, phi=0.66, gammadot=1e-3, integrator=integrator, seed=4)
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        system = System.create(scene)
        system.advance_steps(30)  # moving, overlapping, sheared
        start = copy_state(system.state())
        system.advance_steps(1)
        if system.step != start["step"] + 1 or "row_start" not in start:
            pytest.fail("the step did not run")

        def forces_at(pos, vel, omega, offset):
            state = copy_state(start)
            state.update(pos=pos, vel=vel, omega=omega, offset=offset)
            del state["force"], state["torque"]  # evaluated by the constructor
            other = System(scene, state)
            return other.force, other.torque

        p = system.particles
        m, inertia = p.mass[:, None], p.inertia_axial[:, None]
        dt = scene.dt
        offset_next = advance_offset(start["offset"], scene.gammadot, scene.box_length, dt)
        pos, vel, omega = start["pos"], start["vel"], start["omega"]
        if integrator == "heun":
            force, torque = forces_at(pos, vel, omega, start["offset"])
            pos_p, vel_p = pos + dt * vel, vel + dt * force / m
            omega_p = omega + dt * torque / inertia
            force_p, torque_p = forces_at(pos_p, vel_p, omega_p, offset_next)
            pos_new = pos + 0.5 * dt * (vel + vel_p)
            vel_new = vel + 0.5 * dt * (force + force_p) / m
            omega_new = omega + 0.5 * dt * (torque + torque_p) / inertia
        else:
            force, torque = start["force"], start["torque"]
            pos_new = pos + dt * (vel + 0.5 * dt * force / m)
            force_p, torque_p = forces_at(pos_new, vel + dt * force / m,
                                          omega + dt * torque / inertia, offset_next)
            vel_new = vel + 0.5 * dt * (force + force_p) / m
            omega_new = omega + 0.5 * dt * (torque + torque_p) / inertia
    finally:
        numba.set_num_threads(previous)
    assert np.abs(force_p - force).max() > 1e-6  # the forces did change in the step
    for name, value, expected in (("pos", system.pos, pos_new), ("vel", system.vel, vel_new),
                                  ("omega", system.omega, omega_new)):
        np.testing.assert_allclose(value, expected, rtol=1e-12, atol=1e-15, err_msg=name)
    # Heun keeps the forces at the start of its last step, Verlet at the end
    np.testing.assert_allclose(system.force, force_p if integrator == "verlet" else force,
                               rtol=1e-12, atol=1e-15)
