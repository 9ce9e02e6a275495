"""Lees–Edwards box: minimum image, wrapping and the offset (docs/model.md, section 2).

Convention (engine/box.py): the image of a particle one box up in ``y`` sits
at ``x + offset`` and moves faster by ``gammadot L`` along ``x``.
"""
import itertools
import math

import numpy as np
import pytest

from engine.box import advance_offset, minimum_image, wrap_positions

L = 7.3
GAMMADOT = 0.37          # large, so that a missing velocity shift is obvious
#: Offsets to test: zero, near 0 and L, generic, and after a strain of 1000
#: (offset = frac(1000.37) L, the value a long run has accumulated).
OFFSETS = [0.0, 1e-13, 0.3 * L, 0.5 * L, L - 1e-13, L * math.modf(1000.37)[0]]
#: Positions are O(3 L) at most: a few ulps of that.
ATOL = 1e-12 * L


def pair_quantities(pos, vel, i, j, offset):
    """Separation ``r_j - r_i`` and velocity difference ``v_j - v_i`` of the
    Lees–Edwards minimum image (image velocity shifted by ``image_y
    gammadot L``)."""
    rx, ry, rz, image_y = minimum_image(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0],
                                        pos[j, 1], pos[j, 2], L, offset)
    dv = vel[j] - vel[i]
    dv[0] -= image_y * GAMMADOT * L
    return np.array([rx, ry, rz]), dv


def move_to_image(pos, vel, k, nx, ny, nz, offset):
    """Put particle ``k`` on its periodic image ``(nx, ny, nz)`` boxes away:
    the same physical particle (positions and lab velocities)."""
    pos[k, 0] += nx * L + ny * offset
    pos[k, 1] += ny * L
    pos[k, 2] += nz * L
    vel[k, 0] += ny * GAMMADOT * L


def random_lab_state(rng, n):
    """Positions in the box with lab velocities: affine flow plus noise."""
    pos = rng.uniform(0.0, L, size=(n, 3))
    vel = rng.normal(scale=0.1, size=(n, 3))
    vel[:, 0] += GAMMADOT * pos[:, 1]
    return pos, vel


def close_pairs(pos, offset, limit):
    """Pairs whose minimum-image distance is below ``limit`` (< L/2, so the
    nearest image is unambiguous)."""
    n = pos.shape[0]
    pairs = []
    for i, j in itertools.combinations(range(n), 2):
        r, _ = pair_quantities(pos, np.zeros((n, 3)), i, j, offset)
        if np.linalg.norm(r) < limit:
            pairs.append((i, j))
    return pairs


@pytest.mark.parametrize("offset", OFFSETS)
def test_minimum_image_is_nearest_of_all_images(offset):
    """For every pair with an image closer than ``L/2`` (all that the
    contacts and the neighbour list need), ``minimum_image`` returns the
    nearest of the 27 images of ``j``, image ``(nx, ny, nz)`` at
    ``r_j + (nx L + ny offset, ny L, nz L)``. (Farther pairs may get another
    image: the ``y`` image is chosen first.)"""
    rng = np.random.default_rng(11)
    pos = rng.uniform(0.0, L, size=(400, 3))
    checked = 0
    for i, j in zip(range(0, 400, 2), range(1, 400, 2)):
        rx, ry, rz, image_y = minimum_image(*pos[i], *pos[j], L, offset)
        images = [pos[j] + [nx * L + ny * offset, ny * L, nz * L] - pos[i]
                  for nx, ny, nz in itertools.product((-1, 0, 1), repeat=3)]
        best = min(images, key=np.linalg.norm)
        if np.linalg.norm(best) >= 0.5 * L:
            continue
        checked += 1
        np.testing.assert_allclose([rx, ry, rz], best, rtol=0, atol=ATOL)
        # the y image that was chosen: r_y = y_j - y_i - image_y L
        assert ry == pytest.approx(pos[j, 1] - pos[i, 1] - image_y * L, abs=ATOL)
    assert checked > 50


@pytest.mark.parametrize("offset", OFFSETS)
def test_pair_quantities_unchanged_by_crossing_and_wrapping(offset):
    """Separation and velocity difference of every close pair are the same
    (a) after particles are moved to other periodic images, e.g. just across
    the sheared ``y`` boundary as during a run, and (b) after
    ``wrap_positions`` brings them back; the wrapped state is the original."""
    rng = np.random.default_rng(5)
    n = 60
    pos, vel = random_lab_state(rng, n)
    # particles hugging the sheared boundaries, and near the x and z edges
    pos[:10, 1] = rng.uniform(L - 0.3, L, 10)
    pos[10:20, 1] = rng.uniform(0.0, 0.3, 10)
    pos[:20:2, 0] = rng.uniform(0.0, 0.2, 10)
    pos[1:20:2, 0] = rng.uniform(L - 0.2, L, 10)
    vel[:20, 0] = GAMMADOT * pos[:20, 1] + rng.normal(scale=0.1, size=20)
    original_pos, original_vel = pos.copy(), vel.copy()
    pairs = close_pairs(pos, offset, 0.4 * L)
    assert len(pairs) > 100
    before = [pair_quantities(pos, vel, i, j, offset) for i, j in pairs]

    # Crossing: the top-layer particles move up through y = L (still
    # unwrapped), the bottom layer down through 0; others jump further.
    for k in range(n):
        if k < 10:
            ny = 1
        elif k < 20:
            ny = -1
        else:
            ny = rng.integers(-2, 3)
        move_to_image(pos, vel, k, rng.integers(-2, 3), ny, rng.integers(-2, 3),
                      offset)
    for (i, j), (r0, dv0) in zip(pairs, before):
        r, dv = pair_quantities(pos, vel, i, j, offset)
        np.testing.assert_allclose(r, r0, rtol=0, atol=ATOL)
        np.testing.assert_allclose(dv, dv0, rtol=0, atol=ATOL)

    wrap_positions(pos, vel, L, offset, GAMMADOT)
    assert np.all((pos >= 0.0) & (pos < L))
    for (i, j), (r0, dv0) in zip(pairs, before):
        r, dv = pair_quantities(pos, vel, i, j, offset)
        np.testing.assert_allclose(r, r0, rtol=0, atol=ATOL)
        np.testing.assert_allclose(dv, dv0, rtol=0, atol=ATOL)
    # back where it started (x and z up to a whole period at the edges)
    periodic = pos - original_pos
    periodic -= L * np.round(periodic / L)
    np.testing.assert_allclose(periodic, 0.0, atol=ATOL)
    np.testing.assert_allclose(vel, original_vel, rtol=0, atol=ATOL)


@pytest.mark.parametrize("offset", OFFSETS)
def test_wrapped_positions_lie_in_box(offset):
    """After ``wrap_positions`` every coordinate is in ``[0, L)``, including
    values exactly on the faces, tiny negatives that round to ``L``, and
    positions many boxes away."""
    edge = [0.0, -0.0, L, np.nextafter(L, 0.0), np.nextafter(L, 2 * L), -1e-17,
            -1e-300, 1e-300, -L, 2 * L, 5.5 * L, -7.25 * L, 0.5 * L]
    pos = np.array(list(itertools.product(edge, repeat=3)), dtype=np.float64)
    vel = np.zeros_like(pos)
    wrap_positions(pos, vel, L, offset, GAMMADOT)
    assert np.all(pos >= 0.0) and np.all(pos < L)
    assert np.all(np.isfinite(vel))


@pytest.mark.parametrize("offset", [0.3 * L, L * math.modf(1000.37)[0]])
@pytest.mark.parametrize("y", [-1e-17, -1e-300, np.nextafter(0.0, -1.0)])
def test_wrap_of_particle_just_below_the_box_keeps_the_configuration(offset, y):
    """A particle a hair below ``y = 0`` (less than half an ulp of ``L``)
    belongs to the image above; however ``y`` is rounded, its separation and
    velocity difference to a neighbour must not change on wrapping.

    (``y + L`` rounds to exactly ``L``; the final clamp must then also undo
    the image's ``x``/velocity shift, not only the ``y`` one.)"""
    pos = np.array([[0.4 * L, y, 0.5 * L], [0.4 * L + 0.3, 0.2, 0.5 * L]])
    vel = np.array([[0.01, 0.0, 0.0], [0.02, 0.0, 0.0]])
    r0, dv0 = pair_quantities(pos, vel, 0, 1, offset)
    wrap_positions(pos, vel, L, offset, GAMMADOT)
    r, dv = pair_quantities(pos, vel, 0, 1, offset)
    assert np.all((pos >= 0.0) & (pos < L))
    np.testing.assert_allclose(r, r0, rtol=0, atol=ATOL)
    np.testing.assert_allclose(dv, dv0, rtol=0, atol=ATOL)


def test_offset_accumulates_modulo_box():
    """``advance_offset`` keeps the offset in ``[0, L)`` and after many steps
    equals ``frac(gammadot t) L`` (rounding grows like steps * ulp(L))."""
    gammadot, dt, steps = 1e-2, 0.1, 123_457      # strain 123.457
    offset = 0.0
    for _ in range(steps):
        offset = advance_offset(offset, gammadot, L, dt)
        assert 0.0 <= offset < L
    expected = L * math.modf(gammadot * dt * steps)[0]
    error = (offset - expected + 0.5 * L) % L - 0.5 * L
    assert abs(error) < steps * 4e-16 * L
