"""Reproducible initial states.

Particles are placed uniformly at random in the box at the target density,
with uniformly random orientations, which creates large overlaps. Because the
elastic force is bounded (``|F| <= k_e |grad delta|``), nothing blows up; the
overlaps are then relaxed by FIRE energy minimisation over positions and
orientations (Bitzek et al., PRL 97, 170201, 2006). Below jamming this
reaches a state with essentially no overlap; above it a jammed state.
Finally the velocities are set to the affine shear flow ``gammadot y x`` and
the angular velocities to its rotation rate ``-gammadot/2 z``.

The same seed always gives the same state.
"""
import numpy as np

from .neighbours import max_nonaffine_displacement, needs_rebuild, spatial_order
from .rotation import random_quaternions

#: FIRE parameters: those recommended by Bitzek et al., with a maximum step
#: small enough for the contact stiffness (larger ones were seen to oscillate).
FIRE_DT_START = 0.02
FIRE_DT_MAX = 0.1
FIRE_MIN_STEPS = 5
FIRE_DT_GROW = 1.1
FIRE_DT_SHRINK = 0.5
FIRE_MIX_START = 0.1
FIRE_MIX_DECAY = 0.99


def random_state(scene):
    """Uniform random positions and orientations from the scene's seed.

    The positions are numbered in ``spatial_order`` and get random sizes
    (half of them small): the small ones become particles 0, 2, 4, ... and
    the big ones 1, 3, 5, ... in that order (``Particles``), so that nearby
    particles have nearby numbers and the force sum's thread blocks are slabs
    in ``y`` with few pairs between them."""
    rng = np.random.default_rng(scene.seed)
    n = scene.N
    drawn = rng.uniform(0.0, scene.box_length, size=(n, 3))
    drawn = drawn[spatial_order(drawn, scene.box_length)]
    small = rng.permutation(n) < n // 2
    pos = np.empty_like(drawn)
    pos[0::2] = drawn[small]
    pos[1::2] = drawn[~small]
    state = {"pos": pos, "vel": np.zeros((n, 3)), "omega": np.zeros((n, 3)),
             "quat": random_quaternions(rng, n)}
    return state


def relax(scene, state, system_type, max_iterations=4000, force_tolerance=1e-9):
    """FIRE minimisation of the elastic energy at fixed box, in place on
    ``state['pos']`` and ``state['quat']``. Returns ``(iterations,
    energy_per_particle, max_force)``.

    ``system_type`` evaluates the forces: ``engine.system.System``, passed
    in by the caller (``System.create`` passes itself) so that this module,
    which ``System`` uses, does not import it back."""
    static_scene = scene.replace(gammadot=0.0, k_d=0.0, integrator="heun")
    system = system_type(static_scene, state)
    spheroid = not scene.is_sphere
    velocity = np.zeros_like(system.pos)
    spin = np.zeros_like(system.pos)
    dt = FIRE_DT_START
    mix = FIRE_MIX_START
    since_negative = 0
    largest_reach = 2.0 * system.particles.semi_major.max()
    # Rotations are relaxed in the coordinate a*theta (arc length at the tip),
    # whose generalised force is T/a: its stiffness matches the translational
    # one, so one FIRE step size suits both.
    lever = system.particles.semi_major[:, None]
    max_force = np.inf
    iteration = 0
    for iteration in range(1, max_iterations + 1):
        force, torque = system.evaluate_forces()
        torque = torque / lever
        max_force = np.abs(force).max()
        if spheroid:
            max_force = max(max_force, np.abs(torque).max())
        if max_force < force_tolerance:
            break
        velocity += dt * force
        if spheroid:
            spin += dt * torque
        power = np.sum(force * velocity) + (np.sum(torque * spin) if spheroid else 0.0)
        if power > 0.0:
            v_norm = np.sqrt(np.sum(velocity ** 2) + np.sum(spin ** 2))
            f_norm = np.sqrt(np.sum(force ** 2) + (np.sum(torque ** 2) if spheroid else 0.0))
            velocity = (1.0 - mix) * velocity + mix * v_norm * force / f_norm
            if spheroid:
                spin = (1.0 - mix) * spin + mix * v_norm * torque / f_norm
            since_negative += 1
            if since_negative > FIRE_MIN_STEPS:
                dt = min(dt * FIRE_DT_GROW, FIRE_DT_MAX)
                mix *= FIRE_MIX_DECAY
        else:
            since_negative = 0
            dt *= FIRE_DT_SHRINK
            mix = FIRE_MIX_START
            velocity[:] = 0.0
            spin[:] = 0.0
        system.pos += dt * velocity
        if spheroid:
            _turn(system.quat, dt * spin / lever)
        displacement = max_nonaffine_displacement(system.pos, system.build_pos, 0.0)
        if needs_rebuild(displacement, 0.0, largest_reach, scene.skin, 0.0):
            system.rebuild_neighbours()
    system.rebuild_neighbours()
    energy, _ = system.elastic_energy()
    state["pos"] = system.pos
    state["quat"] = system.quat if spheroid else state["quat"]
    return iteration, energy / scene.N, max_force


def _turn(quat, rotation_vectors):
    """Rotate each orientation by a lab-frame rotation vector (small angles)."""
    angle = np.linalg.norm(rotation_vectors, axis=1)
    half = 0.5 * angle
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(angle > 0, np.sin(half) / angle, 0.5)
    turn = np.concatenate([np.cos(half)[:, None], rotation_vectors * s[:, None]], axis=1)
    # lab-frame rotation: q <- turn * q
    w1, v1 = turn[:, 0], turn[:, 1:]
    w2, v2 = quat[:, 0], quat[:, 1:]
    quat[:, 0] = w1 * w2 - np.einsum("ij,ij->i", v1, v2)
    quat[:, 1:] = w1[:, None] * v2 + w2[:, None] * v1 + np.cross(v1, v2)
    quat /= np.linalg.norm(quat, axis=1)[:, None]


def initial_state(scene, system_type=None, relax_overlaps=True, **relax_options):
    """Random start, relaxed (by ``relax`` with ``system_type``, which it
    then needs), with the affine velocity profile."""
    if relax_overlaps and system_type is None:
        raise TypeError("initial_state: relaxing the overlaps needs system_type "
                        "(engine.system.System)")
    state = random_state(scene)
    if relax_overlaps:
        relax(scene, state, system_type, **relax_options)
    state["vel"] = np.zeros((scene.N, 3))
    state["vel"][:, 0] = scene.gammadot * state["pos"][:, 1]
    state["omega"] = np.zeros((scene.N, 3))
    state["omega"][:, 2] = -0.5 * scene.gammadot
    return state
