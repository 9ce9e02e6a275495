"""Hard cases stay numerically stable (issue #6): physics and numerics.

Organised by the case list of the issue; bad input is in tests/test_bad_input.py.

1. Contact solver at the extremes: aspect ratios from 1 + 1e-12 to 5, size
   ratios up to 140, side by side, tip to tip, T-shaped, crossed, nearly
   tangent (delta = 1 -+ 1e-12), deep overlap (delta = 0.3), coincident
   centres; compared with an independent 40-digit mpmath reference of the
   scale factor, lam*, the contact point and the normal (the float reference
   and the ordinary-shape checks are in tests/test_contact.py, reused here).
2. Edge of contact in a whole system: no contact counted at delta >= 1 by the
   energy, the measurements or the forces (pair-level continuity of the force
   as delta -> 1 is tests/test_forces.py).
3. Long and violent runs: Lees–Edwards offset at strain 1e4, dense sheared
   runs (phi = 0.75, alpha = 2.5 and spheres, gammadot = 1e-2) started at
   strain 1e4 with the neighbour list checked against brute force.
4. Time step: too large a dt is reported (InstabilityError naming dt); the
   default dt = 0.1 on the same scenes is not.

Long cases are scaled down by default; ``SHEARJAM_FULL=1`` runs them at full
length (docs/hard-cases.md). Worst values go to the table printed at the end
of the session (tests/hard_report.py).
"""
import math
from fractions import Fraction

import mpmath
import numba as nb
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from engine import Scene, System
from engine.box import advance_offset, minimum_image
from engine.contact import MAX_NEWTON_ITERATIONS, spheroid_contact
from engine.measure import Sampler
from engine.particles import Particles
from engine.prepare import random_state, relax
from engine.system import InstabilityError, MAX_STEP_FRACTION

from hard_report import FULL, record
from test_contact import (DELTA_RTOL, GEOMETRY_RTOL, LAM_ATOL, TOLERANCE,
                          check_envelope_and_contact_point, check_symmetry, make_pair,
                          perpendicular, random_unit, solve, vectors)
from test_forces import Pair
from test_neighbours import lees_edwards_separations, listed_pairs


# ============================================================================
# 1. Contact solver
# ============================================================================

def mpmath_geometry(pair, digits=40):
    """Independent ``digits``-digit reference of a pair's contact.

    ``F'(lam) = (1 - 2 lam) h + lam (1 - lam) h'`` with ``h = r . G^-1 r`` and
    ``h' = -x . (A_j^-1 - A_i^-1) x``, ``x = G^-1 r`` by an mpmath LU solve of
    the explicit 3x3 matrices; its root in [0, 1] (``F'(0) > 0 > F'(1)``) by
    bisection to 1e-9, polished by Anderson's bracketing method. Returns
    ``delta``, ``lam``, the contact point relative to ``r_i`` (``arm``), the unit
    normal along ``x``, ``F''(lam*)`` and the function ``F'``.
    """
    with mpmath.workdps(digits):
        def inverse(u, a, b):
            uu = mpmath.matrix([mpmath.mpf(float(c)) for c in u])
            a, b = mpmath.mpf(float(a)), mpmath.mpf(float(b))
            return b ** 2 * mpmath.eye(3) + (a ** 2 - b ** 2) * uu * uu.T

        inv_i = inverse(pair["ui"], pair["ai"], pair["bi"])
        inv_j = inverse(pair["uj"], pair["aj"], pair["bj"])
        r = mpmath.matrix([mpmath.mpf(float(c)) for c in pair["r"]])

        def parts(lam):
            x = mpmath.lu_solve((1 - lam) * inv_i + lam * inv_j, r)
            return x, (r.T * x)[0], -(x.T * (inv_j - inv_i) * x)[0]

        def df(lam):
            _, h, dh = parts(lam)
            return (1 - 2 * lam) * h + lam * (1 - lam) * dh

        def df_at(lam):
            """F' at a float lam, in ``digits``-digit arithmetic."""
            with mpmath.workdps(digits):
                return df(mpmath.mpf(float(lam)))

        lo, hi = mpmath.mpf(0), mpmath.mpf(1)
        for _ in range(30):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if df(mid) > 0 else (lo, mid)
        lam = mpmath.findroot(df, (lo, hi), solver="anderson")
        x, h, _ = parts(lam)
        norm = mpmath.norm(x)
        return dict(delta=float(mpmath.sqrt(lam * (1 - lam) * h)), lam=float(lam),
                    arm=np.array([float(v) for v in (1 - lam) * inv_i * x]),
                    normal=np.array([float(v / norm) for v in x]),
                    d2f=float(mpmath.diff(df, lam)), df=df_at)


#: Shapes ``(alpha_i, alpha_j, d_i, d_j)``: nearly spheres, the studied range,
#: alpha = 5, and very different sizes (ratios 14 and 140).
SHAPES = [(1 + 1e-12, 1 + 1e-12, 1.0, 1.4), (1 + 1e-12, 5.0, 1.0, 1.0),
          (1.02, 1.02, 1.4, 1.4), (2.5, 2.5, 1.0, 1.4), (5.0, 5.0, 1.0, 1.0),
          (5.0, 5.0, 1.4, 0.1), (5.0, 1 + 1e-12, 1.4, 0.01), (2.5, 5.0, 0.01, 1.4)]
#: Scale factors: deep overlap and nearly tangent from both sides.
DELTAS = (0.3, 1 - 1e-12, 1 + 1e-12) + ((0.6, 0.95, 1 - 1e-9, 1 + 1e-9, 1.2) if FULL else ())


def configurations(rng):
    """``(name, u_i, u_j, direction of r)`` of the symmetric and generic
    arrangements."""
    u = random_unit(rng)
    p = perpendicular(u, rng)
    q = np.cross(u, p)
    return [("side by side", u, u, p), ("tip to tip", u, u, u),
            ("tip to tip, antiparallel", u, -u, u), ("T", u, p, u), ("T reversed", p, u, u),
            ("crossed", u, p, q), ("nearly parallel", u, u + 1e-8 * p, p + u),
            ("random", random_unit(rng), random_unit(rng), random_unit(rng))]


@pytest.fixture(scope="module")
def hard_pairs():
    """Every shape x arrangement x scale factor (x 3 orientations at full
    length), each with its mpmath reference."""
    rng = np.random.default_rng(606)
    pairs = []
    for _ in range(3 if FULL else 1):
        for alpha_i, alpha_j, d_i, d_j in SHAPES:
            for name, ui, uj, n in configurations(rng):
                for target in DELTAS:
                    pair = make_pair(ui, uj, n, alpha_i, alpha_j, d_i, d_j, target)
                    pair.update(name=name, target=target, d_i=d_i, d_j=d_j,
                                mp=mpmath_geometry(pair))
                    pairs.append(pair)
    return pairs


#: How close to 1, in ulps, a reference ``delta`` may be for the side of
#: ``delta = 1`` to be left open (``check_against_mpmath``).
TANGENT_ULPS = 8


def check_against_mpmath(pair, case):
    """The engine's contact against the 40-digit reference (criteria in
    ``test_contact_matches_high_precision_reference``); records the errors."""
    mp = pair["mp"]
    out = solve(pair)
    delta, grad, arm, lam, iterations = out[0], np.array(out[1:4]), np.array(out[4:7]), \
        out[7], out[8]
    size = pair["ai"] + pair["aj"]
    delta_error = abs(delta - mp["delta"]) / mp["delta"]
    lam_error = abs(lam - mp["lam"])
    point_error = np.linalg.norm(arm - mp["arm"]) / size
    normal_error = np.linalg.norm(grad / np.linalg.norm(grad) - mp["normal"])
    slope = abs(float(mp["df"](lam)))
    record(case, "delta relative error", delta_error)
    record(case, "lam error", lam_error)
    record(case, "contact point error / (a_i + a_j)", point_error)
    record(case, "normal error", normal_error)
    record(case, "|F'(lam)| / (|F''| LAM_ATOL)", slope / (abs(mp["d2f"]) * LAM_ATOL))
    record(case, "iterations (lam start 0.5)", iterations)
    context = (pair.get("name"), pair["ai"], pair["bi"], pair["aj"], pair["bj"], mp["delta"])
    assert delta_error <= DELTA_RTOL, context
    assert lam_error <= LAM_ATOL, context
    assert point_error <= GEOMETRY_RTOL, context
    assert normal_error <= GEOMETRY_RTOL, context
    assert slope <= abs(mp["d2f"]) * LAM_ATOL, context
    # nearly tangent pairs: on the right side of delta = 1, unless the
    # reference lies within a few ulps of 1 (a tangent pair, which the
    # property test can draw: there the rounding of the double-precision
    # inputs alone decides the side)
    if abs(mp["delta"] - 1.0) > TANGENT_ULPS * np.finfo(float).eps:
        assert (delta < 1.0) == (mp["delta"] < 1.0), context
    assert iterations < MAX_NEWTON_ITERATIONS, context


def test_contact_matches_high_precision_reference(hard_pairs):
    """Criterion: against 40-digit mpmath, delta to 1e-10 relative, lam* to
    1e-9, contact point to 1e-8 (a_i + a_j), normal to 1e-8, |F'(lam)| <=
    |F''| 1e-9 (F'(lam*) = 0 within the solver tolerance), delta < 1 exactly
    when the reference says so (delta = 1 -+ 1e-12), and no solve at the
    iteration cap, for every hard shape, arrangement and scale factor."""
    for pair in hard_pairs:
        # the construction put the pair where intended (homogeneity, float reference)
        assert abs(pair["mp"]["delta"] - pair["target"]) <= 1e-14
        check_against_mpmath(pair, "contact: hard pairs vs mpmath")


def test_contact_identities_on_hard_pairs(hard_pairs):
    """Criterion: the exchange symmetry and the envelope / contact-point
    identities of tests/test_contact.py (same tolerances) hold on the hard
    pairs too."""
    for pair in hard_pairs:
        check_symmetry(pair)
        check_envelope_and_contact_point(pair)


def test_iteration_count_is_bounded_from_every_start(hard_pairs):
    """Criterion: from the cold start 0.5, the engine's default start
    d_i/(d_i + d_j), either end of [0, 1] and the converged lam, every solve
    stops before the cap of 60 with delta to 1e-10 relative; a warm start
    needs at most 2 iterations. The worst counts are recorded."""
    for pair in hard_pairs:
        mp_delta = pair["mp"]["delta"]
        starts = {"cold 0.5": 0.5, "default d_i/(d_i+d_j)": pair["d_i"] / (pair["d_i"] + pair["d_j"]),
                  "end 0": 0.0, "end 1": 1.0}
        for label, lam_start in starts.items():
            out = solve(pair, lam_start=lam_start)
            record("contact: iteration count", f"iterations ({label})", out[8])
            assert out[8] < MAX_NEWTON_ITERATIONS
            assert abs(out[0] - mp_delta) <= DELTA_RTOL * mp_delta
        warm = solve(pair, lam_start=solve(pair)[7])
        record("contact: iteration count", "iterations (warm)", warm[8])
        assert warm[8] <= 2
        assert abs(warm[0] - mp_delta) <= DELTA_RTOL * mp_delta


@pytest.mark.parametrize("distance", [0.0, 5e-324, 1e-300, 1e-160, 1e-100, 1e-12])
def test_coincident_centres_at_extreme_shapes(distance):
    """Criterion: coincident and almost coincident centres of the extreme
    shapes give finite output from every start, 0 <= delta <= 10 |r| / b_min,
    lam in [0, 1], fewer than 60 iterations, delta = 0 and a zero gradient at
    r = 0, homogeneity delta = |r| delta(r/|r|) to 1e-10 down to |r| = 1e-100,
    and finite (zero elastic) forces and torques from pair_forces."""
    rng = np.random.default_rng(17)
    for alpha_i, alpha_j, d_i, d_j in SHAPES:
        for name, ui, uj, n in configurations(rng):
            unit = make_pair(ui, uj, n, alpha_i, alpha_j, d_i, d_j, 1.0)
            direction = unit["r"] / np.linalg.norm(unit["r"])
            for lam_start in (0.5, 0.0, 1.0):
                out = solve(dict(unit, r=distance * direction), lam_start=lam_start)
                assert all(math.isfinite(v) for v in out), (name, out)
                assert 0.0 <= out[0] <= 10 * distance / min(unit["bi"], unit["bj"])
                assert 0.0 <= out[7] <= 1.0 and out[8] < MAX_NEWTON_ITERATIONS
                record("contact: coincident centres", "iterations", out[8])
                if distance == 0.0:
                    assert out[0] == 0.0 and out[1:7] == (0.0,) * 6
                if distance >= 1e-100:
                    expected = distance * np.linalg.norm(unit["r"]) ** -1
                    error = abs(out[0] - expected) / expected
                    record("contact: coincident centres", "homogeneity error", error)
                    assert error <= 1e-10
            pair = Pair(distance * direction, unit["ui"], unit["uj"], unit["ai"],
                        unit["bi"], unit["aj"], unit["bj"], True)
            pair.vel = rng.normal(size=(2, 3))
            force, torque_i, torque_j = pair.forces()[:3]
            assert np.all(np.isfinite(force)) and np.all(np.isfinite(torque_i)) \
                and np.all(np.isfinite(torque_j))


log_alpha_excess = st.floats(-12.0, math.log10(4.0))      # alpha - 1 from 1e-12 to 4
log_diameter = st.floats(math.log10(0.01), math.log10(1.4))
scale_factors = st.one_of(st.floats(0.3, 1.5),
                          st.sampled_from([1 - 1e-12, 1 + 1e-12, 1 - 1e-9, 1 + 1e-9]))


@settings(max_examples=300 if FULL else 40)
@given(ui=vectors, uj=vectors, direction=vectors, excess_i=log_alpha_excess,
       excess_j=log_alpha_excess, log_d_i=log_diameter, log_d_j=log_diameter,
       target=scale_factors)
def test_contact_properties_over_extreme_shapes(ui, uj, direction, excess_i, excess_j,
                                                log_d_i, log_d_j, target):
    """Criterion (property-based): for random orientations and directions,
    alpha - 1 log-uniform in [1e-12, 4], diameters log-uniform in [0.01, 1.4]
    and delta in [0.3, 1.5] or within 1e-12 / 1e-9 of 1, the same criteria as
    ``test_contact_matches_high_precision_reference``."""
    pair = make_pair(ui, uj, direction, 1 + 10 ** excess_i, 1 + 10 ** excess_j,
                     10 ** log_d_i, 10 ** log_d_j, target)
    pair["mp"] = mpmath_geometry(pair)
    check_against_mpmath(pair, "contact: property-based vs mpmath")


# ============================================================================
# 2. Edge of contact in a whole system
# ============================================================================

def axis_quaternion(u):
    """A unit quaternion (w, x, y, z) turning the body x axis onto ``u``."""
    u = np.asarray(u, float) / np.linalg.norm(u)
    if u[0] < -1.0 + 1e-12:
        return np.array([0.0, 0.0, 1.0, 0.0])
    q = np.array([1.0 + u[0], 0.0, -u[2], u[1]])
    return q / np.linalg.norm(q)


#: Pairs of the isolated-pair scene (even-numbered particles small, odd big:
#: small-small, small-big, big-big, small-big) and their intended scale factors.
EDGE_PAIRS = [(0, 2), (4, 5), (1, 3), (6, 7)]
EDGE_TARGETS = [1 - 1e-12, 1 + 1e-12, 1 - 1e-9, 1 + 1e-9]


def isolated_pairs(alpha, rng):
    """Four isolated pairs at ``EDGE_TARGETS`` in a dilute box, at rest.
    Returns the scene, the state and the intended pairs (as ``make_pair``
    dicts, ``r`` replaced by the separation the engine sees)."""
    scene = Scene(N=8, alpha=alpha, phi=0.01, gammadot=0.0)
    box = scene.box_length
    sites = box * np.array([[0.25, 0.25, 0.25], [0.75, 0.25, 0.75], [0.25, 0.75, 0.75],
                            [0.75, 0.75, 0.25]])
    pos = np.zeros((8, 3))
    axes = np.tile([1.0, 0.0, 0.0], (8, 1))
    pairs = []
    for (i, j), site, target in zip(EDGE_PAIRS, sites, EDGE_TARGETS):
        d_i, d_j = Particles.of(scene).diameter[[i, j]]
        if alpha == 1.0:
            # spheres: delta = |r| / (R_i + R_j), no solver
            pair = dict(r=random_unit(rng) * target * (d_i + d_j) / 2, ui=axes[i],
                        uj=axes[j], ai=d_i / 2, bi=d_i / 2, aj=d_j / 2, bj=d_j / 2)
        else:
            pair = make_pair(random_unit(rng), random_unit(rng), random_unit(rng),
                             alpha, alpha, d_i, d_j, target)
        pos[i], pos[j] = site - pair["r"] / 2, site + pair["r"] / 2
        pair["r"] = pos[j] - pos[i]
        axes[i], axes[j] = pair["ui"], pair["uj"]
        pairs.append(pair)
    if alpha == 1.0:
        # and one pair at delta = 1 exactly: small spheres one diameter apart
        pos[0], pos[2] = [2.0, 2.0, 2.0], [3.0, 2.0, 2.0]
        pairs[0]["r"] = pos[2] - pos[0]
    state = {"pos": pos, "vel": np.zeros((8, 3)), "omega": np.zeros((8, 3)),
             "quat": np.array([axis_quaternion(u) for u in axes])}
    return scene, state, pairs


@pytest.mark.parametrize("alpha", [1.0, 1.02, 2.5])
def test_no_contact_counted_at_or_beyond_delta_one(alpha):
    """Criterion: in a system of isolated pairs at delta = 1 -+ 1e-12 and
    1 -+ 1e-9 (and exactly 1 for spheres), the pairs in contact by the
    40-digit reference -- and only they -- are counted by the elastic energy
    and the contact measurement, and only their particles feel a force; the
    energy is the sum of (1 - delta)^2 / 2 over them."""
    rng = np.random.default_rng(int(100 * alpha))
    scene, state, pairs = isolated_pairs(alpha, rng)
    system = System(scene, state)
    if alpha > 1.0:  # the orientations are those of the reference pairs
        for (i, j), pair in zip(EDGE_PAIRS, pairs):
            np.testing.assert_allclose(system.axis[[i, j]], [pair["ui"], pair["uj"]],
                                       rtol=0, atol=1e-15)
    deltas = []
    for pair in pairs:
        if alpha == 1.0:
            with mpmath.workdps(40):
                r = [mpmath.mpf(float(c)) for c in pair["r"]]
                deltas.append(float(mpmath.sqrt(sum(c * c for c in r))
                                    / mpmath.mpf(pair["ai"] + pair["aj"])))
        else:
            deltas.append(mpmath_geometry(pair)["delta"])
    touching = [d < 1.0 for d in deltas]
    assert sum(touching) == (1 if alpha == 1.0 else 2)  # the scene is what it says
    energy, contacts = system.elastic_energy()
    assert contacts == sum(touching)
    assert Sampler(scene, ["contacts"]).sample(system)["contacts"] == sum(touching)
    expected_energy = sum(0.5 * (1 - d) ** 2 for d, t in zip(deltas, touching) if t)
    assert energy == pytest.approx(expected_energy, rel=1e-3, abs=1e-300)
    for (i, j), t in zip(EDGE_PAIRS, touching):
        for k in (i, j):
            assert np.any(system.force[k] != 0.0) == t, (i, j, deltas)
            if not t:
                assert not system.torque[k].any()


# ============================================================================
# 3. Long and violent runs
# ============================================================================

@nb.njit(cache=True)
def accumulated_offset(steps, gammadot, box_length, dt):
    """The engine's offset after ``steps`` steps from 0 (``advance_offset``)."""
    offset = 0.0
    for _ in range(steps):
        offset = advance_offset(offset, gammadot, box_length, dt)
    return offset


#: Shear rates at which the offset is accumulated over strain 1e4 (1e7 and,
#: at full length, 1e9 steps of dt = 0.1).
OFFSET_RATES = [1e-2, 1e-4] if FULL else [1e-2]


@pytest.mark.parametrize("gammadot", OFFSET_RATES)
def test_offset_after_strain_1e4_keeps_pair_separations_exact(gammadot):
    """Criterion: after strain 1e4 of steps of dt = 0.1 the offset lies in
    [0, L) and differs from the exact frac(steps gammadot dt) L by at most the
    rounding bound steps ulp(L)/2; and the separations of pairs across the
    sheared boundary computed with it equal the exact ones (rational
    arithmetic on the same floats) to 2 ulp(L): keeping the offset modulo L
    loses nothing, where an unwrapped gammadot t L ~ 1e4 L would cost four
    digits."""
    dt, box = 0.1, Scene(N=256, alpha=2.5, phi=0.75).box_length
    steps = int(round(1e4 / (gammadot * dt)))
    offset = accumulated_offset(steps, gammadot, box, dt)
    assert 0.0 <= offset < box
    exact = (Fraction(gammadot) * Fraction(box) * Fraction(dt) * steps) % Fraction(box)
    error = abs(float(Fraction(offset) - exact))
    error = min(error, box - error)
    record("long: offset at strain 1e4", f"offset error at gammadot {gammadot:g}", error)
    record("long: offset at strain 1e4", f"offset error / (steps ulp(L)/2) at {gammadot:g}",
           error / (steps * np.spacing(box) / 2))
    assert error <= steps * np.spacing(box) / 2

    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(2000):
        xi, xj = rng.uniform(0, box, 2)
        yi, yj = rng.uniform(0, 0.5), rng.uniform(box - 0.5, box)   # across y = 0
        zi, zj = rng.uniform(0, box, 2)
        rx, ry, rz, image = minimum_image(xi, yi, zi, xj, yj, zj, box, offset)
        exact_rx = Fraction(xj) - Fraction(xi) - int(image) * Fraction(offset)
        exact_rx -= Fraction(box) * math.floor(exact_rx / Fraction(box) + Fraction(1, 2))
        worst = max(worst, abs(float(Fraction(rx) - exact_rx)) / np.spacing(box))
        assert image == 1.0
    record("long: offset at strain 1e4", "separation error / ulp(L)", worst)
    assert worst <= 2.0


#: Violent scenes: the densest studied aspect ratio at phi = 0.75 and spheres
#: there, at the highest shear rate, with both integrators.
VIOLENT = [(2.5, "heun"), (2.5, "verlet"), (1.0, "heun"), (1.0, "verlet")]
#: Strain of each violent run (1000 steps; 20000 at full length).
VIOLENT_STRAIN = 20.0 if FULL else 1.0
#: Steps between brute-force checks of the neighbour list.
CHECK_EVERY = 20


@pytest.fixture(scope="module")
def strain_1e4_starts():
    """Relaxed random starts at phi = 0.75 (N = 256, gammadot = 1e-2) with
    the Lees–Edwards offset and strain of strain 1e4 - 0.1, so that each run
    passes the offset wrap; one per aspect ratio, made on first use."""
    cache = {}

    def start(alpha):
        if alpha not in cache:
            scene = Scene(N=256, alpha=alpha, phi=0.75, gammadot=1e-2, seed=3)
            state = random_state(scene)
            state["offset"] = 0.9 * scene.box_length
            relax(scene, state, System)  # at that offset: no jump at the boundary
            state["vel"] = np.zeros((scene.N, 3))
            state["vel"][:, 0] = scene.gammadot * state["pos"][:, 1]
            state["omega"] = np.zeros((scene.N, 3))
            state["omega"][:, 2] = -0.5 * scene.gammadot
            state["strain_start"] = 1e4 - 0.1
            cache[alpha] = (scene, state)
        scene, state = cache[alpha]
        return scene, {k: np.copy(v) for k, v in state.items()}

    return start


@pytest.mark.parametrize("alpha, integrator", VIOLENT)
def test_dense_fast_run_from_strain_1e4_stays_sound(strain_1e4_starts, alpha, integrator):
    """Criterion: a run at phi = 0.75, gammadot = 1e-2, default dt = 0.1,
    started at strain 1e4 - 0.1 (offset 0.9 L), over strain 1 (20 at full
    length): no InstabilityError, every state array finite, quaternion norms
    1 within 1e-12, the offset in [0, L) and the strain bookkeeping exact to
    1e-9, and every pair whose bounding spheres overlap (brute force, every
    20 steps) is in the neighbour list."""
    scene, state = strain_1e4_starts(alpha)
    scene = scene.replace(integrator=integrator)
    system = System(scene, state)
    radius = system.particles.semi_major
    case = f"long: phi 0.75 alpha {alpha:g} {integrator}"
    steps = system.steps_for_strain(VIOLENT_STRAIN)
    wraps, rebuilds, worst_norm, worst_step = 0, 0, 0.0, 0.0
    limit = MAX_STEP_FRACTION * system.particles.semi_minor.min()
    for _ in range(steps // CHECK_EVERY):
        offset_before, build_before = system.offset, system.build_pos.copy()
        system.advance_steps(CHECK_EVERY)
        wraps += system.offset < offset_before
        rebuilds += not np.array_equal(build_before, system.build_pos)
        for name in ("pos", "vel", "omega", "quat", "force", "torque", "pair_lam"):
            assert np.all(np.isfinite(getattr(system, name))), name
        assert 0.0 <= system.offset < system.box_length
        if alpha > 1.0:
            norm_error = np.max(np.abs(np.linalg.norm(system.quat, axis=1) - 1.0))
            worst_norm = max(worst_norm, norm_error)
            assert norm_error <= 1e-12
        nonaffine = system.vel.copy()
        nonaffine[:, 0] -= scene.gammadot * system.pos[:, 1]
        worst_step = max(worst_step, scene.dt * np.linalg.norm(nonaffine, axis=1).max())
        i, j, distance = lees_edwards_separations(system.pos, system.box_length,
                                                  system.offset)
        listed = listed_pairs(system.row_start, system.partner)
        missed = [(a, b) for a, b in zip(*(k[distance < radius[i] + radius[j]].tolist()
                                           for k in (i, j))) if (a, b) not in listed]
        assert not missed, f"step {system.step}: unlisted overlapping pairs {missed}"
    expected_strain = 1e4 - 0.1 + system.step * scene.gammadot * scene.dt
    assert abs(system.strain - expected_strain) <= 1e-9
    assert wraps == math.floor(0.9 + VIOLENT_STRAIN) and rebuilds >= 1
    assert system.elastic_energy()[1] > scene.N   # dense: many contacts
    record(case, "quaternion norm error", worst_norm)
    record(case, "max non-affine step / guard limit", worst_step / limit)
    record(case, "steps", system.step)
    record(case, "neighbour-list rebuilds", rebuilds)


# ============================================================================
# 4. Time step
# ============================================================================

@pytest.mark.parametrize("alpha, integrator", VIOLENT)
@pytest.mark.parametrize("dt", [0.5, 1.0])
def test_too_large_time_step_is_reported_on_dense_scenes(strain_1e4_starts, alpha,
                                                         integrator, dt):
    """Criterion: the dense phi = 0.75 starts (spheres and alpha = 2.5, both
    integrators) advanced with dt = 0.5 or 1.0 stop with InstabilityError
    naming that dt, within 100 steps, before any non-finite value reaches
    the state (the same starts run cleanly at dt = 0.1 above)."""
    scene, state = strain_1e4_starts(alpha)
    system = System(scene.replace(dt=dt, integrator=integrator), state)
    with pytest.raises(InstabilityError, match=f"dt = {dt:g} is too large") as error:
        system.advance_steps(100)
    assert "\n" not in str(error.value)
    record("dt: too large is reported", f"steps to detection (dt {dt:g})", system.step)
    assert "non-finite" not in str(error.value)
