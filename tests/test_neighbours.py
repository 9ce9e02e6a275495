"""Verlet neighbour list under Lees–Edwards shear (engine/neighbours.py).

The list must hold every pair ``i < j`` with ``|r_ij| < a_i + a_j + skin``
(bounding radius = semi-major axis), exactly those, in CSR form with sorted
partners ``j > i``; and the rebuild criterion must make sure that during a run
no pair whose bounding spheres overlap is ever missing from the list.
"""
import math

import numpy as np
import pytest

from engine import Scene, System
from engine.box import wrap_positions
from engine.neighbours import build_pair_list
from engine.particles import Particles


def lees_edwards_separations(pos, box_length, offset):
    """All pairs ``i < j`` and the length of the nearest Lees–Edwards image
    separation, in plain numpy, for any (also unwrapped) positions.

    The image of ``j`` ``ny`` boxes up sits at ``x_j + ny offset``; for each
    ``y`` image the ``x`` and ``z`` images are periodic. The nearest ``y``
    image and its two neighbours are tried."""
    i, j = np.triu_indices(pos.shape[0], k=1)
    d = pos[j] - pos[i]
    ny0 = np.round(d[:, 1] / box_length)
    best = np.full(i.shape, np.inf)
    for ny in (ny0 - 1, ny0, ny0 + 1):
        dy = d[:, 1] - ny * box_length
        dx = d[:, 0] - ny * offset
        dx -= box_length * np.round(dx / box_length)
        dz = d[:, 2] - box_length * np.round(d[:, 2] / box_length)
        best = np.minimum(best, np.sqrt(dx * dx + dy * dy + dz * dz))
    return i, j, best


def listed_pairs(row_start, partner):
    """The pairs of a CSR half list as a set of ``(i, j)``."""
    first = np.repeat(np.arange(row_start.shape[0] - 1), np.diff(row_start))
    return set(zip(first.tolist(), partner.tolist()))


def check_csr(row_start, partner, n):
    """Structure: monotone row pointers, partners ``> i`` and increasing."""
    assert row_start.shape == (n + 1,) and row_start[0] == 0
    assert row_start[-1] == partner.shape[0]
    assert np.all(np.diff(row_start) >= 0)
    for i in range(n):
        row = partner[row_start[i]:row_start[i + 1]]
        assert np.all(row > i) and np.all(row < n)
        assert np.all(np.diff(row) > 0)


def random_configuration(scene, seed):
    """Uniform random positions in the box, with extra particles hugging
    the sheared ``y`` faces and the ``x`` faces (wrapped, as the list needs)."""
    rng = np.random.default_rng(seed)
    box = scene.box_length
    pos = rng.uniform(0.0, box, size=(scene.N, 3))
    quarter = scene.N // 4
    pos[:quarter, 1] = rng.uniform(0.0, 0.3, quarter)
    pos[quarter:2 * quarter, 1] = rng.uniform(box - 0.3, box, quarter)
    pos[:quarter:3, 0] = rng.uniform(box - 0.2, box, len(pos[:quarter:3]))
    pos[0] = [0.0, 0.0, 0.0]
    pos[1] = np.nextafter(box, 0.0)
    return pos


#: Offsets: zero, near 0 and L, generic, and after a strain of 1000.
OFFSET_FRACTIONS = [0.0, 1e-13, 0.2731, 0.5, 0.8123, 1.0 - 1e-13,
                    math.modf(1000.37)[0]]


@pytest.mark.parametrize("alpha, phi, N", [(1.0, 0.5, 256), (1.0, 0.3, 512),
                                           (2.5, 0.3, 256)])
@pytest.mark.parametrize("fraction", OFFSET_FRACTIONS)
def test_list_equals_brute_force(alpha, phi, N, fraction):
    """The cell-list search gives exactly the brute-force pair list
    (``brute_force=True``) and the pairs found by an independent numpy
    all-pairs search, for random configurations and several offsets."""
    scene = Scene(N=N, alpha=alpha, phi=phi)
    box = scene.box_length
    offset = fraction * box
    particles = Particles.of(scene)
    radius = particles.semi_major
    cells = int(box / (2.0 * radius.max() + scene.skin))
    assert cells >= 3, "the cell search must be the path under test"
    for seed in (1, 2):
        pos = random_configuration(scene, seed)
        row_start, partner = build_pair_list(pos, radius, scene.skin, box, offset,
                                             False)
        check_csr(row_start, partner, N)
        brute_row_start, brute_partner = build_pair_list(pos, radius, scene.skin, box,
                                                         offset, True)
        np.testing.assert_array_equal(row_start, brute_row_start)
        np.testing.assert_array_equal(partner, brute_partner)

        i, j, distance = lees_edwards_separations(pos, box, offset)
        within = distance < radius[i] + radius[j] + scene.skin
        expected = set(zip(i[within].tolist(), j[within].tolist()))
        assert listed_pairs(row_start, partner) == expected
        assert len(expected) > N      # a meaningful number of pairs


def test_first_member_above_a_particle_by_bisection():
    """The cell search starts each cell at its first member above ``i``
    (``neighbours._first_above``): at every place of an increasing list,
    in the whole list and in parts of it, empty ones included."""
    from engine.neighbours import _first_above

    values = np.array([2, 3, 5, 8, 13, 21], dtype=np.int64)
    for start in range(values.shape[0] + 1):
        for end in range(start, values.shape[0] + 1):
            for i in range(0, 23):
                above = [m for m in range(start, end) if values[m] > i]
                assert _first_above(values, start, end, i) == (above[0] if above else end)


@pytest.mark.parametrize("fraction", [0.0, 0.4, math.modf(1000.37)[0]])
def test_list_after_rewrapping_unwrapped_positions(fraction):
    """Positions a run has carried out of the box (any image), wrapped with
    the Lees–Edwards rule, give the list of the original configuration."""
    scene = Scene(N=256, alpha=1.0, phi=0.5)
    box = scene.box_length
    offset = fraction * box
    radius = Particles.of(scene).semi_major
    pos = random_configuration(scene, 7)
    reference = build_pair_list(pos, radius, scene.skin, box, offset, False)
    rng = np.random.default_rng(8)
    moved = pos.copy()
    ny = rng.integers(-2, 3, scene.N)
    moved[:, 0] += ny * offset + rng.integers(-2, 3, scene.N) * box
    moved[:, 1] += ny * box
    moved[:, 2] += rng.integers(-2, 3, scene.N) * box
    wrap_positions(moved, np.zeros_like(moved), box, offset, 0.0)
    row_start, partner = build_pair_list(moved, radius, scene.skin, box, offset, False)
    assert listed_pairs(row_start, partner) == listed_pairs(*reference)


@pytest.mark.parametrize("alpha, integrator", [(1.0, "heun"), (1.5, "verlet")])
def test_no_contact_missed_during_sheared_run(alpha, integrator):
    """In a dense sheared run (several list rebuilds, the offset wrapping past
    L), every pair whose bounding spheres overlap -- found by brute force
    with the Lees–Edwards minimum image on the current, unwrapped
    positions -- is in the list at every check (every 5 steps)."""
    scene = Scene(N=128, alpha=alpha, phi=0.6, gammadot=1e-2, dt=0.1, seed=4,
                  integrator=integrator)
    system = System.create(scene)
    radius = system.particles.semi_major
    box = system.box_length
    rebuilds = 0
    offset_wraps = 0
    overlapping_seen = 0
    for _ in range(400):                   # 2000 steps, strain 2
        build_before = system.build_pos.copy()
        offset_before = system.offset
        system.advance_steps(5)
        rebuilds += not np.array_equal(build_before, system.build_pos)
        offset_wraps += system.offset < offset_before
        i, j, distance = lees_edwards_separations(system.pos, box, system.offset)
        overlapping = distance < radius[i] + radius[j]
        listed = listed_pairs(system.row_start, system.partner)
        missed = [(a, b) for a, b in zip(i[overlapping].tolist(),
                                         j[overlapping].tolist())
                  if (a, b) not in listed]
        assert not missed, f"step {system.step}: unlisted overlapping pairs {missed}"
        overlapping_seen += int(overlapping.sum())
    assert np.all(np.isfinite(system.pos))
    assert rebuilds >= 5
    assert offset_wraps >= 1
    assert overlapping_seen > 400 * scene.N     # a dense system: many candidates


# -- Numbering along space (neighbours.species_order, renumber_pairs) ----------

def test_species_order_keeps_every_parity_and_follows_space():
    from engine.neighbours import ORDER_SLAB, fold_slabs, species_order
    box = Scene(N=300, alpha=1.0, phi=0.5).box_length
    n = 301  # odd: one more small particle than big ones
    pos = np.random.default_rng(3).uniform(0.0, box, size=(n, 3))
    order = species_order(pos, box)
    assert np.array_equal(np.sort(order), np.arange(n))
    assert np.all(order[0::2] % 2 == 0) and np.all(order[1::2] % 2 == 1)
    slabs = max(1, int(box / ORDER_SLAB))
    width = box / slabs
    for parity in (0, 1):
        p = pos[order[parity::2]]
        # the slabs in the folded order (neighbours.spatial_order)
        key = np.stack([fold_slabs(np.floor(p[:, 1] / width), slabs),
                        fold_slabs(np.floor(p[:, 2] / width), slabs), p[:, 0]], 1)
        steps = np.diff(key, axis=0)
        # lexicographically non-decreasing: the first nonzero difference is > 0
        nonzero = steps != 0
        leading = steps[np.arange(len(steps)), nonzero.argmax(axis=1)]
        assert np.all(leading >= 0)


@pytest.mark.parametrize("fraction", [0.0, 0.2731])
def test_a_renumbered_list_is_the_list_of_the_renumbered_particles(fraction):
    """``renumber_pairs`` gives exactly the list built from the renumbered
    positions, and every pair keeps its warm start, as ``1 - lam`` where its
    members swap roles."""
    from engine.neighbours import renumber_pairs, species_order
    scene = Scene(N=400, alpha=2.0, phi=0.4)
    box = scene.box_length
    offset = fraction * box
    pos = random_configuration(scene, seed=5)
    a = Particles.of(scene).semi_major
    row_start, partner = build_pair_list(pos, a, scene.skin, box, offset, False)
    lam = np.random.default_rng(6).uniform(0.05, 0.95, partner.shape[0])
    order = species_order(pos, box)
    new_row_start, new_partner, new_lam = renumber_pairs(row_start, partner, lam, order)
    built = build_pair_list(pos[order], a, scene.skin, box, offset, False)
    assert np.array_equal(new_row_start, built[0])
    assert np.array_equal(new_partner, built[1])
    old_first = np.repeat(np.arange(scene.N), np.diff(row_start))
    old_lam = dict(zip(zip(old_first.tolist(), partner.tolist()), lam.tolist()))
    new_first = np.repeat(np.arange(scene.N), np.diff(new_row_start))
    swapped = 0
    for m, j, value in zip(new_first.tolist(), new_partner.tolist(), new_lam.tolist()):
        i_old, j_old = int(order[m]), int(order[j])
        if i_old < j_old:
            assert value == old_lam[(i_old, j_old)]
        else:
            assert value == 1.0 - old_lam[(j_old, i_old)]
            swapped += 1
    assert swapped > 0


def _by_species_and_place(system):
    """Positions (wrapped) and velocities sorted by parity and position:
    comparable between numberings."""
    pos = system.pos.copy()
    vel = system.vel.copy()
    wrap_positions(pos, vel, system.box_length, system.offset, system.scene.gammadot)
    parity = np.arange(system.scene.N) % 2
    order = np.lexsort((pos[:, 2], pos[:, 0], np.round(pos[:, 1], 6), parity))
    return pos[order], vel[order]


@pytest.mark.parametrize("alpha", [1.0, 1.5])
def test_renumbering_runs_the_same_physics_and_resumes_bit_for_bit(alpha, monkeypatch):
    """A run that numbers its particles anew at every rebuild follows the
    run that does not, to rounding (the sums run in another order); and its
    state continues bit for bit."""
    import engine.system as system_module
    scene = Scene(N=256, alpha=alpha, phi=0.62, gammadot=1e-3)
    start = System.create(scene).state()
    plain = System(scene, start)
    monkeypatch.setattr(system_module, "RENUMBER_MIN_N", 1)
    renumbered = System(scene, start)
    assert renumbered.renumbers and not plain.renumbers
    plain.advance_strain(0.2)
    renumbered.advance_strain(0.2)
    assert renumbered.renumberings == renumbered.neighbour_rebuilds >= 2
    assert not np.array_equal(renumbered.pos, plain.pos)  # it did renumber
    pos_a, vel_a = _by_species_and_place(plain)
    pos_b, vel_b = _by_species_and_place(renumbered)
    np.testing.assert_allclose(pos_b, pos_a, rtol=0, atol=1e-9)
    np.testing.assert_allclose(vel_b, vel_a, rtol=0, atol=1e-9)
    energy_a, contacts_a = plain.elastic_energy()
    energy_b, contacts_b = renumbered.elastic_energy()
    assert contacts_a == contacts_b
    assert energy_b == pytest.approx(energy_a, rel=1e-8)
    resumed = System(scene, renumbered.state())
    renumbered.advance_strain(0.02)
    resumed.advance_strain(0.02)
    assert resumed.renumberings > 0
    for name in ("pos", "vel", "omega", "quat", "partner", "pair_lam"):
        assert np.array_equal(getattr(resumed, name), getattr(renumbered, name)), name
