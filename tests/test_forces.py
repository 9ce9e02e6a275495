"""Tests of the contact forces and torques (engine/forces.py, docs/model.md, sections 3-4).

``pair_forces`` is called on small hand-built systems (two particles, or a
small cluster) in a large box, so that the Lees–Edwards images only matter
where a test puts a pair across the sheared boundary on purpose. Expected
values are computed independently in the tests:

* the elastic force and torques are minus the derivatives of the pair energy
  ``V = (k_e/2) (1 - delta)^2`` under translations and rotations, by central
  finite differences of ``delta`` from the contact solver run to a tight
  tolerance;
* the dissipative force is ``-k_d vC`` with the contact velocity assembled in
  the test from the velocities, the angular velocities and the contact point;
* the cap, the pair balance and the edge of contact follow from the
  definitions of docs/model.md, section 3.
"""
import math

import numpy as np
import pytest

from engine import specialise
from engine.contact import sphere_contact, spheroid_contact
from engine.forces import (PAIR_WINDOW, cross_block_pair_forces, new_pair_window,
                           solve_pair_window, sum_pair_forces, window_geometry)
from engine.jit import kernel
from engine.records import Bodies, Configuration, PairList, Params, new_scratch

BOX = 50.0


def records(first, partner, pos, vel, omega, axis, a, b, lam, box=BOX, offset=0.0,
            gammadot=0.0, k_d=None, mu=math.inf, bounds=None):
    """The records of the force kernels for hand-built pairs: every pair
    listed as crossing two blocks (or the blocks ``bounds``), so that its
    terms are stored in the scratch. Returns ``(pairs, config, bodies,
    params, scratch)``."""
    n, count = pos.shape[0], first.shape[0]
    # the transpose: pairs by second member, ascending
    col_pair = np.concatenate([np.flatnonzero(partner == i)
                               for i in range(n)]).astype(np.int64)
    col_start = np.concatenate([[0], np.cumsum([np.sum(partner == i) for i in range(n)])])
    row_start = np.searchsorted(first, np.arange(n + 1)).astype(np.int64)
    pairs = PairList(first, partner, row_start,
                     col_start.astype(np.int64), col_pair, lam, pos.copy())
    config = Configuration(pos, vel, omega, np.zeros((0, 4)), axis, np.zeros((n, 3)),
                           np.zeros((n, 3)), offset, 0.0)
    bodies = Bodies(a, b, np.ones(n), np.ones(n), np.ones(n))
    params = Params(0.0, box, gammadot, K_E, K_D if k_d is None else k_d, mu, TOLERANCE,
                    0.0, 0.0)
    scratch = new_scratch(n, count, np.array([0, 1, n]) if bounds is None else bounds,
                          np.arange(count), False)
    return pairs, config, bodies, params, scratch
CENTRE = np.full(3, BOX / 2)
K_E = 1.0
K_D = 0.5
#: Production stopping tolerance of the contact solver on ``lam``.
TOLERANCE = 1e-10
#: Tolerance used to evaluate the energy for finite differences: ``delta``
#: is then exact to rounding (its error is second order in the lam error).
TIGHT = 1e-14
#: Central-difference step: truncation ~ h^2 V''' ~ 1e-12, rounding
#: ~ 1e-16 V / h ~ 1e-10, so derivatives are good to ~1e-9 relative.
FD_STEP = 1e-6
#: Relative tolerance for finite-difference derivatives: the ~1e-9 above plus
#: the production solve's force error, first order in its lam error (<= 1e-10)
#: times (a/b)^2 <= 16 (~2e-9); one decade of margin.
FD_RTOL = 1e-8


# ----------------------------------------------------------------------------
# Helpers
# ----------------------------------------------------------------------------

def spheroid_shape(alpha, d):
    """Semi-axes ``(a, b)``, docs/model.md eq. (1.1)."""
    return alpha ** (2.0 / 3.0) * d / 2.0, alpha ** (-1.0 / 3.0) * d / 2.0


def random_unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def rotate(u, axis, angle):
    """Rodrigues rotation of ``u`` by ``angle`` about the unit ``axis``."""
    return (u * math.cos(angle) + np.cross(axis, u) * math.sin(angle)
            + axis * (axis @ u) * (1.0 - math.cos(angle)))


def geometry(r, ui, uj, ai, bi, aj, bj, spheroid, tolerance=TIGHT):
    """``(delta, grad, arm, lam)`` of a pair from the contact functions."""
    if spheroid:
        out = spheroid_contact(tuple(r), tuple(ui), tuple(uj), (ai, bi), (aj, bj), 0.5,
                               tolerance)
        return out[0], np.array(out[1:4]), np.array(out[4:7]), out[7]
    out = sphere_contact(tuple(r), ai, aj)
    return out[0], np.array(out[1:4]), np.array(out[4:7]), None


def energy(r, ui, uj, ai, bi, aj, bj, spheroid):
    """Pair energy ``V = (k_e/2) (1 - delta)^2`` for ``delta < 1``, else 0."""
    delta = geometry(r, ui, uj, ai, bi, aj, bj, spheroid)[0]
    return 0.5 * K_E * (1.0 - delta) ** 2 if delta < 1.0 else 0.0


class Pair:
    """Two particles ``i = 0`` and ``j = 1`` with ``r = r_j - r_i``.

    ``i`` sits at the centre of the box unless positions are given.
    """

    def __init__(self, r, ui, uj, ai, bi, aj, bj, spheroid, pos=None):
        self.r = np.asarray(r, float)
        self.ui, self.uj = np.asarray(ui, float), np.asarray(uj, float)
        self.ai, self.bi, self.aj, self.bj = ai, bi, aj, bj
        self.spheroid = spheroid
        self.pos = (np.array([CENTRE, CENTRE + self.r]) if pos is None
                    else np.asarray(pos, float))
        self.vel = np.zeros((2, 3))
        self.omega = np.zeros((2, 3))

    @classmethod
    def random(cls, rng, alpha, target_delta, spheroid=True):
        """Random sizes (1 or 1.4) and orientations, ``delta = target_delta``."""
        d_i, d_j = rng.choice([1.0, 1.4], size=2)
        ai, bi = spheroid_shape(alpha, d_i)
        aj, bj = spheroid_shape(alpha, d_j)
        ui, uj, n = random_unit(rng), random_unit(rng), random_unit(rng)
        delta_unit = geometry(n, ui, uj, ai, bi, aj, bj, spheroid)[0]
        return cls(n * target_delta / delta_unit, ui, uj, ai, bi, aj, bj, spheroid)

    def geometry(self, tolerance=TIGHT):
        return geometry(self.r, self.ui, self.uj, self.ai, self.bi, self.aj, self.bj,
                        self.spheroid, tolerance)

    def energy(self, r=None, ui=None, uj=None):
        return energy(self.r if r is None else r, self.ui if ui is None else ui,
                      self.uj if uj is None else uj, self.ai, self.bi, self.aj, self.bj,
                      self.spheroid)

    def forces(self, k_d=K_D, mu=math.inf, capped=False, gammadot=0.0, offset=0.0,
               box=BOX, swap=False, lam_start=0.5):
        """``pair_forces`` on this pair: ``(F_i, torque_i, torque_j, lam, iterations)``.

        ``swap`` lists the pair as ``(j, i)`` instead; the results are then
        returned for that order (force on j, torque on j, torque on i)."""
        first, partner = (np.array([1]), np.array([0])) if swap else (np.array([0]), np.array([1]))
        pair_lam = np.array([lam_start])
        # Listed as crossing two blocks: the pair's terms are stored.
        pairs, config, bodies, params, scratch = records(
            first, partner, self.pos, self.vel, self.omega, np.array([self.ui, self.uj]),
            np.array([self.ai, self.aj]), np.array([self.bi, self.bj]), pair_lam, box,
            offset, gammadot, k_d, mu)
        # Through the variant the engine runs (the flags as literals).
        iterations = specialise.call(cross_block_pair_forces, pairs, config, bodies, params,
                                     scratch, bool(self.spheroid), bool(capped))
        return (scratch.pair_force[0], scratch.pair_torque_i[0], scratch.pair_torque_j[0],
                pair_lam[0], iterations)

    def contact_velocity(self, image_shift=np.zeros(3)):
        """``vC = v_i + w_i x (r_C - r_i) - v_j' - w_j x (r_C - r_j)`` with
        ``v_j' = v_j + image_shift`` (the velocity of j's image)."""
        arm = self.geometry()[2]
        return (self.vel[0] + np.cross(self.omega[0], arm)
                - (self.vel[1] + image_shift) - np.cross(self.omega[1], arm - self.r))


def randomise_motion(pair, rng, speed=1.0):
    pair.vel = speed * rng.normal(size=(2, 3))
    pair.omega = speed * rng.normal(size=(2, 3))


SHAPES = [(1.0, False), (1.02, True), (2.0, True), (4.0, True)]
SHAPE_IDS = ["sphere", "alpha1.02", "alpha2", "alpha4"]


# ----------------------------------------------------------------------------
# Elastic force and torque: minus the gradient of the pair energy
# ----------------------------------------------------------------------------

@pytest.mark.parametrize("alpha, spheroid", SHAPES, ids=SHAPE_IDS)
def test_force_is_minus_energy_gradient(alpha, spheroid):
    """F_el on i equals -dV/dr_i by central differences (r = r_j - r_i, so
    moving i by +h e changes r by -h e), for overlapping pairs from deep
    (delta = 0.4) to shallow (delta = 0.99) overlap."""
    rng = np.random.default_rng(100 + int(100 * alpha))
    for _ in range(20):
        pair = Pair.random(rng, alpha, rng.uniform(0.4, 0.99), spheroid)
        force = pair.forces(k_d=0.0)[0]
        expected = np.empty(3)
        for d in range(3):
            e = np.zeros(3)
            e[d] = FD_STEP
            # V(r_i + h e) - V(r_i - h e) = V(r - h e) - V(r + h e)
            expected[d] = -(pair.energy(r=pair.r - e) - pair.energy(r=pair.r + e)) / (2 * FD_STEP)
        assert np.linalg.norm(force) > 0.0
        assert np.allclose(force, expected, rtol=0, atol=FD_RTOL * np.linalg.norm(force))


@pytest.mark.parametrize("alpha, spheroid", SHAPES, ids=SHAPE_IDS)
def test_torques_are_minus_energy_derivative_under_rotation(alpha, spheroid):
    """torque_i . e = -dV/dtheta for a rotation of u_i by theta about e = x, y, z
    (and the same for j): the torque about each centre, (r_C - r_k) x F, is the
    generalised force of the rotation. Spheres carry no elastic torque."""
    rng = np.random.default_rng(200 + int(100 * alpha))
    for _ in range(15):
        pair = Pair.random(rng, alpha, rng.uniform(0.4, 0.99), spheroid)
        force, torque_i, torque_j = pair.forces(k_d=0.0)[:3]
        scale = np.linalg.norm(force) * (pair.ai + pair.aj)
        for e in np.eye(3):
            dv_i = (pair.energy(ui=rotate(pair.ui, e, FD_STEP))
                    - pair.energy(ui=rotate(pair.ui, e, -FD_STEP))) / (2 * FD_STEP)
            dv_j = (pair.energy(uj=rotate(pair.uj, e, FD_STEP))
                    - pair.energy(uj=rotate(pair.uj, e, -FD_STEP))) / (2 * FD_STEP)
            assert abs(torque_i @ e + dv_i) <= FD_RTOL * scale
            assert abs(torque_j @ e + dv_j) <= FD_RTOL * scale
        if not spheroid:
            assert np.linalg.norm(torque_i) <= 1e-14 * scale
            assert np.linalg.norm(torque_j) <= 1e-14 * scale


# ----------------------------------------------------------------------------
# Pair balance: momentum and angular momentum
# ----------------------------------------------------------------------------

def cluster(rng, count, alpha):
    """``count`` random spheroids packed close together in the middle of the
    box, with random velocities and angular velocities; all pairs listed
    (``i < j``), ordered by ``i`` as ``sum_pair_forces`` expects."""
    d = rng.choice([1.0, 1.4], size=count)
    a, b = spheroid_shape(alpha, d)
    pos = CENTRE + rng.uniform(-0.8, 0.8, size=(count, 3))
    axis = np.array([random_unit(rng) for _ in range(count)])
    first, partner = np.array([(i, j) for i in range(count)
                               for j in range(i + 1, count)]).T.copy()
    return dict(pos=pos, vel=rng.normal(size=(count, 3)), omega=rng.normal(size=(count, 3)),
                axis=axis, a=np.ascontiguousarray(a), b=np.ascontiguousarray(b),
                first=first, partner=partner)


def run_cluster(c, first, partner, mu=math.inf, capped=False):
    n = first.shape[0]
    # listed as crossing blocks: every pair's terms stored
    pairs, config, bodies, params, scratch = records(
        first, partner, c["pos"], c["vel"], c["omega"], c["axis"], c["a"], c["b"],
        np.full(n, 0.5), mu=mu)
    specialise.call(cross_block_pair_forces, pairs, config, bodies, params, scratch, True,
                    bool(capped))
    return scratch.pair_force, scratch.pair_torque_i, scratch.pair_torque_j, scratch.touching


@pytest.mark.parametrize("capped", [False, True])
def test_pair_balance(capped):
    """With dissipation, random velocities and angular velocities (and the cap):
    for every pair, torque_i + torque_j + r_i x F_i + r_j x F_j = 0 with
    F_j = -F_i (angular momentum about the origin is conserved); listing the
    pair as (j, i) gives F_j = -F_i and the two torques exchanged; and the
    per-particle totals of sum_pair_forces have zero net force and zero net
    angular momentum change."""
    rng = np.random.default_rng(300)
    c = cluster(rng, 8, 2.0)
    mu = 0.3 if capped else math.inf
    force, torque_i, torque_j, touching = run_cluster(c, c["first"], c["partner"], mu,
                                                      capped)
    back = run_cluster(c, c["partner"], c["first"], mu, capped)
    for k, (i, j) in enumerate(zip(c["first"], c["partner"])):
        f = force[k]
        scale = np.linalg.norm(f) * BOX
        moment = torque_i[k] + torque_j[k] + np.cross(c["pos"][i], f) + np.cross(c["pos"][j], -f)
        assert np.linalg.norm(moment) <= 1e-14 * scale
        assert np.allclose(back[0][k], -f, rtol=0, atol=1e-12 * np.linalg.norm(f))
        assert np.allclose(back[1][k], torque_j[k], rtol=0, atol=1e-12 * scale)
        assert np.allclose(back[2][k], torque_i[k], rtol=0, atol=1e-12 * scale)
        assert touching[k] == (np.linalg.norm(f) > 0.0) == back[3][k]
    assert touching.sum() >= 5  # the cluster is dense enough to test something

    count = c["pos"].shape[0]
    # one block per particle: every pair was stored above
    pairs, config, bodies, params, scratch = records(
        c["first"], c["partner"], c["pos"], c["vel"], c["omega"], c["axis"], c["a"], c["b"],
        np.full(len(c["first"]), 0.5), mu=mu, bounds=np.arange(count + 1))
    scratch = scratch._replace(touching=touching, pair_force=force, pair_torque_i=torque_i,
                               pair_torque_j=torque_j)
    specialise.call(sum_pair_forces, pairs, config, bodies, params, scratch, True, bool(capped))
    total_force, total_torque = config.force, config.torque
    big = np.abs(force).max()
    assert np.allclose(total_force.sum(axis=0), 0.0, rtol=0, atol=1e-13 * big * count)
    net = total_torque.sum(axis=0) + np.cross(c["pos"], total_force).sum(axis=0)
    assert np.allclose(net, 0.0, rtol=0, atol=1e-13 * big * BOX * count)


# ----------------------------------------------------------------------------
# Dissipation and the Lees–Edwards image
# ----------------------------------------------------------------------------

GAMMADOT = 0.01
SHEAR_BOX = 10.0
OFFSET = 3.7


def boundary_pair(rng, where):
    """A pair of alpha = 2 spheroids with separation ``r`` (delta ~ 0.8) and its
    positions and image shift in a box of side 10 with offset 3.7.

    ``interior``: both inside. ``bottom``: i near y = 0, j near y = L; the
    minimum image of j is one box below j, at ``(x_j - offset, y_j - L)``,
    moving at ``v_j - gammadot L x``. ``top``: i near y = L, j near y = 0; the
    image is one box above, moving at ``v_j + gammadot L x``. The x positions
    are near the x faces as well, so the x wrap is exercised too."""
    pair = Pair.random(rng, 2.0, 0.8)
    while abs(pair.r[1]) < 0.3:  # j must land well inside the box below
        pair = Pair.random(rng, 2.0, 0.8)
    L = SHEAR_BOX
    if where == "interior":
        ri = np.array([5.0, 5.0, 5.0])
        rj, shift = ri + pair.r, 0.0
    elif where == "bottom":
        # delta(-r) = delta(r) (centrally symmetric shapes): make r_y < 0
        pair.r *= -np.sign(pair.r[1])
        ri = np.array([L - 0.2, 0.1, 5.0])      # x_j wraps: x_i + r_x + offset > L
        r = pair.r
        rj = np.array([(ri[0] + r[0] + OFFSET) % L, ri[1] + r[1] + L, ri[2] + r[2]])
        shift = -GAMMADOT * L
    else:
        pair.r *= np.sign(pair.r[1])
        ri = np.array([0.2, L - 0.1, 5.0])      # x_j wraps: x_i + r_x - offset < 0
        r = pair.r
        rj = np.array([(ri[0] + r[0] - OFFSET) % L, ri[1] + r[1] - L, ri[2] + r[2]])
        shift = GAMMADOT * L
    assert 0.0 <= rj[0] < L and 0.0 <= rj[1] < L  # j is a real particle inside the box
    pair.pos = np.array([ri, rj])
    # lab velocities: affine flow plus a non-affine part, so the image shift matters
    pair.vel = 0.05 * rng.normal(size=(2, 3))
    pair.vel[:, 0] += GAMMADOT * pair.pos[:, 1]
    pair.omega = 0.05 * rng.normal(size=(2, 3))
    return pair, np.array([shift, 0.0, 0.0])


@pytest.mark.parametrize("where", ["interior", "bottom", "top"])
def test_dissipative_force_is_minus_kd_contact_velocity(where):
    """F(k_d) - F(k_d = 0) = -k_d vC with vC from the contact point, the
    angular velocities and the Lees–Edwards image velocity of j; the torques
    carry the same arm. Across the sheared y boundary this checks the image
    separation (delta as for the unwrapped pair) and the velocity shift."""
    rng = np.random.default_rng({"interior": 1, "bottom": 2, "top": 3}[where])
    for _ in range(10):
        pair, shift = boundary_pair(rng, where)
        kw = dict(gammadot=GAMMADOT, offset=OFFSET, box=SHEAR_BOX)
        total, torque_i, torque_j, lam, _ = pair.forces(**kw)
        elastic = pair.forces(k_d=0.0, **kw)[0]
        delta, grad, arm, lam_ref = pair.geometry()
        assert abs(lam - lam_ref) <= 1e-9
        assert np.allclose(elastic, -K_E * (1.0 - delta) * grad, rtol=0,
                           atol=1e-8 * np.linalg.norm(elastic))
        expected = -K_D * pair.contact_velocity(shift)
        assert np.allclose(total - elastic, expected, rtol=0, atol=1e-8 * np.linalg.norm(total))
        scale = np.linalg.norm(total) * (pair.ai + pair.aj)
        assert np.allclose(torque_i, np.cross(arm, total), rtol=0, atol=1e-8 * scale)
        assert np.allclose(torque_j, np.cross(arm - pair.r, -total), rtol=0, atol=1e-8 * scale)
        # a wrong sign of the image shift would change vC by 2 gammadot L = 0.2
        wrong = -K_D * pair.contact_velocity(-shift)
        if where != "interior":
            assert np.linalg.norm(wrong - expected) > 0.05


# ----------------------------------------------------------------------------
# Cap on the tangential dissipative force
# ----------------------------------------------------------------------------

@pytest.mark.parametrize("alpha, spheroid", SHAPES, ids=SHAPE_IDS)
def test_cap_on_tangential_dissipation(alpha, spheroid):
    """mu finite: the tangential part (perpendicular to n = grad delta/|grad|)
    of F_dis is cut to mu |F_el| when it exceeds it, direction kept, and the
    normal part is unchanged; when it does not exceed it nothing changes.
    mu = 0 removes it; mu = inf or very large equals the uncapped force."""
    rng = np.random.default_rng(400 + int(100 * alpha))
    bound = 0
    for _ in range(15):
        pair = Pair.random(rng, alpha, rng.uniform(0.6, 0.98), spheroid)
        randomise_motion(pair, rng, speed=rng.choice([0.01, 1.0]))
        # the normal exactly as the engine computes it (same solve, same start)
        delta, grad, arm, _ = pair.geometry(tolerance=TOLERANCE)
        n = grad / np.linalg.norm(grad)
        elastic = pair.forces(k_d=0.0)[0]
        free = pair.forces()[0] - elastic
        free_t = free - (free @ n) * n
        for mu in (0.0, 0.1, 0.5):
            total, torque_i, torque_j = pair.forces(mu=mu, capped=True)[:3]
            capped = total - elastic
            capped_t = capped - (capped @ n) * n
            limit = mu * np.linalg.norm(elastic)
            scale = np.linalg.norm(free) + np.linalg.norm(elastic)
            assert abs(capped @ n - free @ n) <= 1e-13 * scale
            if np.linalg.norm(free_t) > limit:
                bound += 1
                assert abs(np.linalg.norm(capped_t) - limit) <= 1e-13 * scale
                if mu > 0.0:
                    assert np.allclose(capped_t / limit, free_t / np.linalg.norm(free_t),
                                       rtol=0, atol=1e-12 * scale / limit)
            else:
                assert np.allclose(capped, free, rtol=0, atol=1e-13 * scale)
            size = pair.ai + pair.aj
            assert np.allclose(torque_i, np.cross(arm, total), rtol=0, atol=1e-12 * scale * size)
            assert np.allclose(torque_j, np.cross(arm - pair.r, -total), rtol=0,
                               atol=1e-12 * scale * size)
        uncapped = pair.forces()
        for mu in (math.inf, 1e12):
            capped = pair.forces(mu=mu, capped=True)
            for got, want in zip(capped[:3], uncapped[:3]):
                assert np.allclose(got, want, rtol=0, atol=1e-14 * np.linalg.norm(want))
    assert bound >= 10  # the cap did bind in enough of the cases


# ----------------------------------------------------------------------------
# Edge of contact
# ----------------------------------------------------------------------------

@pytest.mark.parametrize("alpha, spheroid", SHAPES, ids=SHAPE_IDS)
def test_force_vanishes_continuously_at_contact_edge(alpha, spheroid):
    """As delta -> 1 from below (at rest, so only the elastic force acts) the
    force and torques are (1 - delta) |grad delta| and go to zero linearly in
    eps = 1 - delta, for eps = 1e-3, 1e-6, 1e-9. At delta = 1 + 1e-12 (inside
    the bounding spheres, so the solver runs) and beyond the bounding spheres
    the force and torques are exactly zero, even with dissipation and motion
    (the dashpot acts only in contact)."""
    rng = np.random.default_rng(500 + int(100 * alpha))
    for _ in range(5):
        base = Pair.random(rng, alpha, 1.0, spheroid)
        unit = base.r  # delta(unit) = 1 up to rounding
        delta_unit = base.geometry()[0]
        previous = None
        for eps in (1e-3, 1e-6, 1e-9):
            pair = Pair(unit * (1.0 - eps) / delta_unit, base.ui, base.uj, base.ai,
                        base.bi, base.aj, base.bj, spheroid)
            # the separation the engine sees, rounded by the positions in the box
            pair.r = pair.pos[1] - pair.pos[0]
            delta, grad = pair.geometry()[:2]
            # positions ~25 round r by ~4e-15: delta is 1 - eps to that precision
            assert abs((1.0 - delta) - eps) <= 1e-14
            force, torque_i, torque_j = pair.forces(k_d=0.0)[:3]
            size = pair.ai + pair.aj
            assert np.linalg.norm(force) == pytest.approx((1.0 - delta) * np.linalg.norm(grad),
                                                         rel=1e-8)
            ratio = np.linalg.norm(force) / eps
            assert ratio == pytest.approx(np.linalg.norm(grad), rel=1e-14 / eps + 1e-8)
            assert np.linalg.norm(torque_i) <= 2 * eps * np.linalg.norm(grad) * size
            assert np.linalg.norm(torque_j) <= 2 * eps * np.linalg.norm(grad) * size
            if previous is not None:
                assert np.linalg.norm(force) < 1e-2 * previous
            previous = np.linalg.norm(force)

        outside = Pair(unit * (1.0 + 1e-12) / delta_unit, base.ui, base.uj, base.ai,
                       base.bi, base.aj, base.bj, spheroid)
        far = Pair(unit / np.linalg.norm(unit) * (base.ai + base.aj) * 1.001, base.ui,
                   base.uj, base.ai, base.bi, base.aj, base.bj, spheroid)
        for pair in (outside, far):
            pair.r = pair.pos[1] - pair.pos[0]
            assert pair.geometry()[0] >= 1.0
            randomise_motion(pair, rng)
            for capped in (False, True):
                force, torque_i, torque_j = pair.forces(mu=0.5, capped=capped)[:3]
                assert not force.any() and not torque_i.any() and not torque_j.any()


@pytest.mark.parametrize("d_i, d_j", [(1.0, 1.0), (1.0, 1.4)])
def test_tip_contact_inside_bounding_spheres(d_i, d_j):
    """Tip to tip along the common axis, delta = |r| / (a_i + a_j): a contact
    just inside the bounding spheres (delta = 1 - 1e-6) is found, with the
    elastic force along -r of magnitude (1 - delta) / (a_i + a_j)."""
    ai, bi = spheroid_shape(3.0, d_i)
    aj, bj = spheroid_shape(3.0, d_j)
    u = np.array([0.0, 0.6, 0.8])
    eps = 1e-6
    pair = Pair(u * (ai + aj) * (1.0 - eps), u, u, ai, bi, aj, bj, True)
    pair.r = pair.pos[1] - pair.pos[0]
    force = pair.forces(k_d=0.0)[0]
    delta = np.linalg.norm(pair.r) / (ai + aj)
    assert np.allclose(force, -(1.0 - delta) / (ai + aj) * u, rtol=0,
                       atol=1e-6 * np.linalg.norm(force))


def test_solver_state_and_iteration_count():
    """pair_forces stores the converged lam* for the next warm start, returns
    the solver's iteration count (0 on the sphere path), and a warm-started
    second evaluation needs 1-2 iterations and gives the same force."""
    rng = np.random.default_rng(600)
    pair = Pair.random(rng, 2.5, 0.7)
    force, _, _, lam, iterations = pair.forces()
    assert abs(lam - pair.geometry()[3]) <= 1e-9
    assert 1 <= iterations < 20
    again, _, _, lam_again, warm_iterations = pair.forces(lam_start=lam)
    assert warm_iterations <= 2
    assert np.allclose(again, force, rtol=0, atol=1e-9 * np.linalg.norm(force))
    sphere = Pair.random(rng, 1.0, 0.7, spheroid=False)
    assert sphere.forces()[4] == 0


@kernel
def _windows(end, holds_crossing, pairs, config, bodies, params, scratch, solved, visited,
             geometry):
    """``forces.solve_pair_window`` over the rows of particles ``0 .. end -
    1`` as a block that ends at ``end``, window by window: the pairs it
    solves (``solved``), those a pass must visit (``visited``) and the
    solved pairs' geometry (``geometry``, one row each). Returns the counts
    of both."""
    lanes = new_pair_window()
    rows_end = pairs.row_start[end]
    solves_total = 0
    visits_total = 0
    for window_start in range(0, rows_end, PAIR_WINDOW):
        solves, visits = solve_pair_window((window_start,
                                            min(window_start + PAIR_WINDOW, rows_end)),
                                           end, holds_crossing, pairs, config, bodies,
                                           params, scratch, lanes)
        for m in range(solves):
            solved[solves_total + m] = lanes.solve[m]
            row = window_geometry(m, lanes.columns, lanes.result, lanes.outcome)
            geometry[solves_total + m, :11] = np.array(row[:11])
            geometry[solves_total + m, 11] = row[11]
        for m in range(visits):
            visited[visits_total + m] = lanes.visit[m]
        solves_total += solves
        visits_total += visits
    return solves_total, visits_total


@pytest.mark.parametrize("holds_crossing", [True, False],
                         ids=["rows with crossing pairs", "rows of the last block"])
def test_pair_windows_visit_every_pair_in_contact_and_solve_as_one_pair_at_a_time(
        holds_crossing):
    """``forces.solve_pair_window`` (the spheroid block pass's cheap tests,
    branch-free lists and vectorised solves) lists every own pair in contact,
    by an unscreened solve, and every crossing pair marked ``touching``, in
    increasing order, and drops pairs that overlap as bounding spheres but
    are apart; and every pair it solves has, bit for bit, the geometry and
    warm start ``contact.spheroid_contact`` gives it alone. For a block
    that ends below ``N`` (its rows hold crossing pairs) and for the last
    block (they hold none: the loop without the crossing branch)."""
    from engine import Scene, System
    system = System.create(Scene(N=128, alpha=2.0, phi=0.72, gammadot=1e-3, dt=0.05))
    p = system.particles
    first, partner, n = system._first, system.partner, system.scene.N
    axis = system.axis
    # particles from end on play another block: their pairs cross
    end = n // 2 if holds_crossing else n
    rows_end = system.row_start[end]  # the pairs of the rows of particles 0 .. end - 1
    rng = np.random.default_rng(3)
    touching = rng.random(first.shape[0]) < 0.5
    scratch = system._scratch._replace(touching=touching)
    lam_start = system.pair_lam.copy()
    pairs = system._pairs(lam_start.copy())
    solved = np.zeros(rows_end, dtype=np.int64)
    visited = np.zeros(rows_end, dtype=np.int64)
    geometry = np.zeros((rows_end, 12))
    solves, visits = _windows(end, holds_crossing, pairs,
                              system._configuration()._replace(axis=axis),
                              system._bodies, system._params, scratch, solved, visited,
                              geometry)
    kept = visited[:visits]
    assert np.all(np.diff(kept) > 0)
    in_contact, in_reach = [], []
    for k, (i, j) in enumerate(zip(first[:rows_end], partner[:rows_end])):
        r = system.pos[j] - system.pos[i]
        r -= system.box_length * np.round(r / system.box_length)  # offset is 0 here
        delta = spheroid_contact(tuple(r), tuple(axis[i]), tuple(axis[j]),
                                 (p.semi_major[i], p.semi_minor[i]),
                                 (p.semi_major[j], p.semi_minor[j]), 0.5, 1e-10)[0]
        own = j < end
        if own and delta < 1.0:
            in_contact.append(k)
        if own and r @ r < (p.semi_major[i] + p.semi_major[j]) ** 2:
            in_reach.append(k)
    crossing_touching = np.flatnonzero(touching[:rows_end] & (partner[:rows_end] >= end))
    assert system.offset == 0.0 and len(in_contact) >= 20
    assert set(in_contact) | set(crossing_touching) <= set(kept)
    assert set(kept) <= set(in_reach) | set(crossing_touching)
    assert len(kept) - len(crossing_touching) < len(in_reach)
    assert set(solved[:solves]) == set(kept) - set(crossing_touching)
    # The same bits as the scalar solve, and the warm starts it leaves.
    for k, row in zip(solved[:solves], geometry[:solves]):
        i, j = first[k], partner[k]
        r = tuple(row[7:10])
        alone = spheroid_contact(r, tuple(axis[i]), tuple(axis[j]),
                                 (p.semi_major[i], p.semi_minor[i]),
                                 (p.semi_major[j], p.semi_minor[j]), lam_start[k],
                                 system._params.tolerance, 1.0)
        assert np.array_equal(row[[0, 1, 2, 3, 4, 5, 6, 11]],
                              np.array(alone[:7] + (alone[8],))), k
        assert pairs.lam[k] == alone[7]
