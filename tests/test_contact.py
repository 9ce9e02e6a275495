"""Tests of the Perram–Wertheim contact geometry (engine/contact.py, docs/model.md, section 3).

The engine solves ``max_lam F(lam)`` by safeguarded Newton with a Woodbury
solve of ``G(lam) y = r``. The tests compare it with an independent reference
(explicit 3x3 matrices, ``numpy.linalg.solve``, scipy's bounded maximisation
polished by a root search on ``F'``, and a 40-digit mpmath check of that
reference), and check the exact identities of the contact function: symmetry
under exchange of the particles, homogeneity in ``r``, rotation invariance, the
envelope identity ``r . grad delta = delta``, the contact point lying on both
rescaled surfaces, and the sphere limit.

Every check runs at the production solver tolerance ``1e-10`` on ``lam``
(``Scene.contact_tolerance``). The last Newton step bounds the error of
``lam*`` (``<= 1e-10``); the error of ``delta`` is second order in it, so
``delta`` is good to rounding (~1e-15 relative).
"""
import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, strategies as st
from scipy.optimize import brentq, minimize_scalar
from scipy.spatial.transform import Rotation

from engine.contact import (MAX_NEWTON_ITERATIONS, WINDOW_AXIS_I, WINDOW_AXIS_J,
                            WINDOW_INPUT_ROWS, WINDOW_LAM_START, WINDOW_RESULTS,
                            WINDOW_SEPARATION, WINDOW_SHAPE_I, WINDOW_SHAPE_J,
                            WINDOW_VECTOR, pad_window, separated_along_centre_line,
                            sphere_contact, spheroid_contact, spheroid_contact_window)

#: Production stopping tolerance of the solver on ``lam`` (Scene default).
TOLERANCE = 1e-10
#: Relative accuracy required of ``delta`` (the brief: 1e-10; measured ~1e-15).
DELTA_RTOL = 1e-10
#: Accuracy of ``lam*``: the solver's last Newton step is below ``TOLERANCE``
#: and estimates the remaining error; allow a factor 10 on that estimate.
LAM_ATOL = 10 * TOLERANCE
#: Relative accuracy of quantities first order in the error of lam (grad,
#: contact point) when two solves are compared: each lam is within 1e-10
#: (the last Newton step), and their sensitivity to lam is at most a few
#: times (a/b)^2 <= 16; measured differences are ~1e-14.
GEOMETRY_RTOL = 1e-8
#: Distances are drawn so that ``delta`` spans deep overlap to beyond contact.
DELTA_RANGE = (0.3, 1.5)


# ----------------------------------------------------------------------------
# Independent reference
# ----------------------------------------------------------------------------

def spheroid_shape(alpha, d):
    """Semi-axes ``(a, b)`` of a prolate spheroid of aspect ratio ``alpha`` and
    nominal diameter ``d`` (volume ``pi d^3 / 6``, docs/model.md eq. (1.2))."""
    return alpha ** (2.0 / 3.0) * d / 2.0, alpha ** (-1.0 / 3.0) * d / 2.0


def shape_inverse(u, a, b):
    """Explicit ``A^-1 = b^2 I + (a^2 - b^2) u u^T`` as a 3x3 matrix."""
    return b * b * np.eye(3) + (a * a - b * b) * np.outer(u, u)


def shape_matrix(u, a, b):
    """Explicit ``A = I / b^2 + (1/a^2 - 1/b^2) u u^T``: ``x . A x = 1`` is the surface."""
    return np.eye(3) / (b * b) + (1.0 / (a * a) - 1.0 / (b * b)) * np.outer(u, u)


def reference_f(lam, r, inv_i, inv_j):
    """``F(lam) = lam (1 - lam) r . G(lam)^-1 r`` by a dense solve."""
    x = np.linalg.solve((1.0 - lam) * inv_i + lam * inv_j, r)
    return lam * (1.0 - lam) * (r @ x)


def reference_df(lam, r, inv_i, inv_j):
    """``F'(lam)`` by a dense solve, and ``h = r . G^-1 r`` (its natural scale).

    ``h' = -x . (A_j^-1 - A_i^-1) x`` and ``F' = (1 - 2 lam) h + lam (1 - lam) h'``.
    """
    x = np.linalg.solve((1.0 - lam) * inv_i + lam * inv_j, r)
    h = r @ x
    dh = -x @ (inv_j - inv_i) @ x
    return (1.0 - 2.0 * lam) * h + lam * (1.0 - lam) * dh, h


def reference_contact(r, inv_i, inv_j):
    """``(delta, lam*)`` by bounded maximisation, polished by a root search on F'.

    Brent's bounded search only resolves ``lam*`` to ~sqrt(machine eps) (``F``
    is flat at its maximum); ``brentq`` on ``F'`` in a bracket around it gives
    ``lam*`` to rounding. ``F`` at the maximum is insensitive to either.
    """
    coarse = minimize_scalar(lambda lam: -reference_f(lam, r, inv_i, inv_j),
                             bounds=(0.0, 1.0), method="bounded",
                             options={"xatol": 1e-12}).x
    lam = coarse
    for width in (1e-7, 1e-5, 1e-3):
        lo, hi = max(coarse - width, 0.0), min(coarse + width, 1.0)
        d_lo = reference_df(lo, r, inv_i, inv_j)[0]
        d_hi = reference_df(hi, r, inv_i, inv_j)[0]
        if d_lo > 0.0 > d_hi:
            lam = brentq(lambda l: reference_df(l, r, inv_i, inv_j)[0], lo, hi,
                         xtol=1e-16, rtol=1e-15)
            break
    else:  # pragma: no cover - F' changes sign within 1e-3 of Brent's maximum
        raise AssertionError("could not bracket the maximum of F")
    return math.sqrt(reference_f(lam, r, inv_i, inv_j)), lam


def mpmath_contact(r, ui, uj, ai, bi, aj, bj, lam_guess, digits=40):
    """``(delta, lam*)`` in ``digits``-digit arithmetic: ``F`` by an mpmath LU
    solve, its maximum by a root search on mpmath's numerical derivative."""
    with mpmath.workdps(digits):
        def inverse(u, a, b):
            uu = mpmath.matrix([mpmath.mpf(c) for c in u])
            a, b = mpmath.mpf(a), mpmath.mpf(b)
            return b ** 2 * mpmath.eye(3) + (a ** 2 - b ** 2) * uu * uu.T

        inv_i, inv_j = inverse(ui, ai, bi), inverse(uj, aj, bj)
        rr = mpmath.matrix([mpmath.mpf(c) for c in r])

        def f(lam):
            x = mpmath.lu_solve((1 - lam) * inv_i + lam * inv_j, rr)
            return lam * (1 - lam) * (rr.T * x)[0]

        lam = mpmath.findroot(lambda l: mpmath.diff(f, l), mpmath.mpf(lam_guess))
        return float(mpmath.sqrt(f(lam))), float(lam)


# ----------------------------------------------------------------------------
# Pairs
# ----------------------------------------------------------------------------

def random_unit(rng):
    """A uniformly random unit vector."""
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def perpendicular(u, rng):
    """A random unit vector perpendicular to ``u``."""
    v = np.cross(u, random_unit(rng))
    return v / np.linalg.norm(v)


def make_pair(ui, uj, direction, alpha_i, alpha_j, d_i, d_j, target_delta):
    """A pair with the given orientations and shapes, its separation along
    ``direction`` scaled (by homogeneity) so that the reference ``delta`` is
    ``target_delta``; the reference values are stored with it."""
    ui = np.asarray(ui, float) / np.linalg.norm(ui)
    uj = np.asarray(uj, float) / np.linalg.norm(uj)
    n = np.asarray(direction, float) / np.linalg.norm(direction)
    ai, bi = spheroid_shape(alpha_i, d_i)
    aj, bj = spheroid_shape(alpha_j, d_j)
    inv_i, inv_j = shape_inverse(ui, ai, bi), shape_inverse(uj, aj, bj)
    delta_unit, _ = reference_contact(n, inv_i, inv_j)
    r = n * (target_delta / delta_unit)
    delta_ref, lam_ref = reference_contact(r, inv_i, inv_j)
    return dict(r=r, ui=ui, uj=uj, ai=ai, bi=bi, aj=aj, bj=bj, inv_i=inv_i,
                inv_j=inv_j, delta_ref=delta_ref, lam_ref=lam_ref)


def random_pair(rng):
    """Random shapes (alpha log-uniform in [1.001, 4], d in {1, 1.4}),
    uniformly random orientations and direction, delta in ``DELTA_RANGE``."""
    alpha_i, alpha_j = np.exp(rng.uniform(math.log(1.001), math.log(4.0), size=2))
    d_i, d_j = rng.choice([1.0, 1.4], size=2)
    return make_pair(random_unit(rng), random_unit(rng), random_unit(rng),
                     alpha_i, alpha_j, d_i, d_j, rng.uniform(*DELTA_RANGE))


def special_pairs(rng):
    """Configurations where symmetry makes the solve degenerate or extreme:
    parallel, antiparallel, nearly parallel and crossed axes; tip-to-tip,
    side-by-side and T contacts; the most elongated and the least elongated
    shapes; equal and unequal sizes."""
    pairs = []
    for alpha_i, alpha_j, d_i, d_j in [(4.0, 4.0, 1.0, 1.0), (4.0, 4.0, 1.0, 1.4),
                                       (1.001, 4.0, 1.4, 1.0), (1.001, 1.001, 1.0, 1.4),
                                       (2.0, 3.0, 1.4, 1.4)]:
        u = random_unit(rng)
        p = perpendicular(u, rng)
        q = np.cross(u, p)
        tilt = u + 1e-8 * p
        for ui, uj, n in [(u, u, u),          # tip to tip, parallel
                          (u, -u, u),         # tip to tip, antiparallel
                          (u, u, p),          # side by side
                          (u, p, q),          # crossed, separation along the common normal
                          (u, p, u),          # T: tip of i against the side of j
                          (p, u, u),          # T: side of i against the tip of j
                          (u, tilt, p + u),   # nearly parallel, oblique separation
                          (u, u, random_unit(rng))]:
            for target in (0.3, 0.999, 1.2):
                pairs.append(make_pair(ui, uj, n, alpha_i, alpha_j, d_i, d_j, target))
    return pairs


def solve(pair, lam_start=0.5, tolerance=TOLERANCE):
    """The engine's ``spheroid_contact`` on a pair dictionary."""
    return spheroid_contact(tuple(pair["r"]), tuple(pair["ui"]), tuple(pair["uj"]),
                            (pair["ai"], pair["bi"]), (pair["aj"], pair["bj"]), lam_start,
                            tolerance)


def swapped(pair):
    """The same pair seen from ``j``: particles exchanged, ``r -> -r``."""
    return dict(pair, r=-pair["r"], ui=pair["uj"], uj=pair["ui"], ai=pair["aj"],
                bi=pair["bj"], aj=pair["ai"], bj=pair["bi"], inv_i=pair["inv_j"],
                inv_j=pair["inv_i"], lam_ref=1.0 - pair["lam_ref"])


@pytest.fixture(scope="module")
def pairs():
    """300 random pairs plus the special configurations, with reference values."""
    rng = np.random.default_rng(20240611)
    return [random_pair(rng) for _ in range(300)] + special_pairs(rng)


# ----------------------------------------------------------------------------
# Checks shared by the example-based and the property-based tests
# ----------------------------------------------------------------------------

def check_against_reference(pair):
    """delta to 1e-10 relative, lam* to 1e-9, and F'(lam) ~ 0 at the engine's lam."""
    out = solve(pair)
    delta, lam = out[0], out[7]
    assert abs(delta - pair["delta_ref"]) <= DELTA_RTOL * pair["delta_ref"]
    assert abs(lam - pair["lam_ref"]) <= LAM_ATOL
    # F' is linear in the error of lam near lam*, F'(lam) ~ F''(lam*) (lam - lam*),
    # so |F'| is bounded by |F''| LAM_ATOL (F'' by central differences of F').
    df, h = reference_df(lam, pair["r"], pair["inv_i"], pair["inv_j"])
    step = 1e-6
    d2f = (reference_df(min(lam + step, 1.0), pair["r"], pair["inv_i"], pair["inv_j"])[0]
           - reference_df(max(lam - step, 0.0), pair["r"], pair["inv_i"], pair["inv_j"])[0]) / (
               min(lam + step, 1.0) - max(lam - step, 0.0))
    assert abs(df) <= abs(d2f) * LAM_ATOL + 1e-14 * h


def check_symmetry(pair):
    """Exchanging the particles (and r -> -r) gives the same delta, lam -> 1 - lam,
    and the same contact point ``r_i + arm_ij = r_j + arm_ji`` (with r_i = 0)."""
    fwd = solve(pair)
    bwd = solve(swapped(pair))
    assert abs(fwd[0] - bwd[0]) <= 1e-13 * fwd[0]
    assert abs(fwd[7] + bwd[7] - 1.0) <= 2 * LAM_ATOL
    point_ij = np.array(fwd[4:7])
    point_ji = pair["r"] + np.array(bwd[4:7])
    scale = pair["ai"] + pair["aj"]
    assert np.allclose(point_ij, point_ji, rtol=0, atol=GEOMETRY_RTOL * scale)


def check_homogeneity_and_rotation(pair, scale, rotation):
    """delta(s r) = s delta(r) with lam* and grad unchanged; a joint rotation Q
    of r, u_i, u_j leaves delta and lam* unchanged and rotates grad and arm."""
    base = solve(pair)
    delta, grad, arm, lam = base[0], np.array(base[1:4]), np.array(base[4:7]), base[7]

    scaled = solve(dict(pair, r=scale * pair["r"]))
    assert abs(scaled[0] - scale * delta) <= 1e-13 * scale * delta
    assert abs(scaled[7] - lam) <= 2 * LAM_ATOL
    size = pair["ai"] + pair["aj"]
    assert np.allclose(scaled[1:4], grad, rtol=0, atol=GEOMETRY_RTOL * np.linalg.norm(grad))
    assert np.allclose(scaled[4:7], scale * arm, rtol=0, atol=GEOMETRY_RTOL * scale * size)

    q = rotation.as_matrix()
    turned = solve(dict(pair, r=q @ pair["r"], ui=q @ pair["ui"], uj=q @ pair["uj"]))
    assert abs(turned[0] - delta) <= 1e-13 * delta
    assert abs(turned[7] - lam) <= 2 * LAM_ATOL
    assert np.allclose(turned[1:4], q @ grad, rtol=0, atol=GEOMETRY_RTOL * np.linalg.norm(grad))
    assert np.allclose(turned[4:7], q @ arm, rtol=0, atol=GEOMETRY_RTOL * size)


def check_envelope_and_contact_point(pair):
    """``r . grad delta = delta`` (Euler: delta is homogeneous of degree 1 in r);
    ``arm = (1-lam) A_i^-1 x = r - lam A_j^-1 x`` with ``x = G^-1 r`` from a
    dense solve; and the contact point lies on both surfaces scaled by delta,
    ``arm . A_i arm = delta^2 = (arm - r) . A_j (arm - r)``, which holds only
    at the maximiser."""
    out = solve(pair)
    delta, grad, arm, lam = out[0], np.array(out[1:4]), np.array(out[4:7]), out[7]
    r = pair["r"]
    assert abs(r @ grad - delta) <= 1e-13 * delta

    x = np.linalg.solve((1.0 - lam) * pair["inv_i"] + lam * pair["inv_j"], r)
    size = pair["ai"] + pair["aj"]
    assert np.allclose(arm, (1.0 - lam) * pair["inv_i"] @ x, rtol=0, atol=1e-13 * size)
    assert np.allclose(arm, r - lam * pair["inv_j"] @ x, rtol=0, atol=1e-13 * size)
    # grad delta = lam (1 - lam) x / delta (docs/model.md eq. (3.6))
    assert np.allclose(grad, lam * (1.0 - lam) * x / delta, rtol=0,
                       atol=1e-12 * np.linalg.norm(grad))

    a_i = shape_matrix(pair["ui"], pair["ai"], pair["bi"])
    a_j = shape_matrix(pair["uj"], pair["aj"], pair["bj"])
    other = arm - r
    # Exact only at lam*: first order in the error of lam (<= LAM_ATOL),
    # with a sensitivity of a few times (a/b)^2 <= 16 (measured worst: 3e-10).
    assert abs(arm @ a_i @ arm - delta ** 2) <= 100 * LAM_ATOL * delta ** 2
    assert abs(other @ a_j @ other - delta ** 2) <= 100 * LAM_ATOL * delta ** 2


# ----------------------------------------------------------------------------
# Tests
# ----------------------------------------------------------------------------

def test_reference_is_accurate_to_high_precision():
    """The float reference itself agrees with a 40-digit mpmath maximisation
    (delta to 1e-14, lam* to 1e-12), so it can judge the engine to 1e-10."""
    rng = np.random.default_rng(7)
    for _ in range(12):
        pair = random_pair(rng)
        delta_mp, lam_mp = mpmath_contact(pair["r"], pair["ui"], pair["uj"], pair["ai"],
                                          pair["bi"], pair["aj"], pair["bj"], pair["lam_ref"])
        assert abs(pair["delta_ref"] - delta_mp) <= 1e-14 * delta_mp
        assert abs(pair["lam_ref"] - lam_mp) <= 1e-12
        out = solve(pair)
        assert abs(out[0] - delta_mp) <= DELTA_RTOL * delta_mp
        assert abs(out[7] - lam_mp) <= LAM_ATOL


def test_scale_factor_matches_reference(pairs):
    """Scale factor to 1e-10 relative, lam* to 1e-9 and F'(lam*) ~ 0 on 300
    random pairs (alpha 1.001..4, sizes 1 and 1.4, delta 0.3..1.5) and on the
    special configurations (parallel, crossed, tip-to-tip, T, ...)."""
    for pair in pairs:
        check_against_reference(pair)


def test_exchange_symmetry(pairs):
    """F_ij = F_ji: the contact is a property of the pair, not of its order."""
    for pair in pairs:
        check_symmetry(pair)


def test_homogeneity_and_rotation_invariance(pairs):
    """delta is homogeneous of degree 1 in r and invariant under joint rotations."""
    rng = np.random.default_rng(3)
    for pair in pairs[:100]:
        scale = 10.0 ** rng.uniform(-3.0, 3.0)
        check_homogeneity_and_rotation(pair, scale, Rotation.random(random_state=rng))


def test_envelope_identity_and_contact_point(pairs):
    """r . grad delta = delta, and the contact point identities of docs/model.md (3.5), (3.6)."""
    for pair in pairs:
        check_envelope_and_contact_point(pair)


def test_gradient_matches_finite_differences(pairs):
    """grad delta (envelope theorem) equals central differences of delta in r.

    Step h = 1e-6: truncation O(h^2) ~ 1e-12, rounding ~1e-16/h ~ 1e-10, so
    the difference is good to ~1e-9 relative; asserted at 1e-8."""
    h = 1e-6
    for pair in pairs[:60]:
        out = solve(pair, tolerance=1e-14)
        grad = np.array(out[1:4])
        fd = np.empty(3)
        for d in range(3):
            step = np.zeros(3)
            step[d] = h
            plus = solve(dict(pair, r=pair["r"] + step), lam_start=out[7], tolerance=1e-14)[0]
            minus = solve(dict(pair, r=pair["r"] - step), lam_start=out[7], tolerance=1e-14)[0]
            fd[d] = (plus - minus) / (2 * h)
        assert np.allclose(grad, fd, rtol=0, atol=1e-8 * np.linalg.norm(grad))


@pytest.mark.parametrize("d_i, d_j", [(1.0, 1.0), (1.0, 1.4), (1.4, 1.0), (1.4, 1.4)])
def test_sphere_limit(d_i, d_j):
    """At alpha = 1 + 1e-9 the spheroid solver agrees with the closed sphere
    form (delta, grad, arm) to 1e-8 relative: the shapes differ from spheres by
    ~1e-9 relative. At alpha = 1 exactly (a = b) it agrees to rounding."""
    rng = np.random.default_rng(11)
    R_i, R_j = d_i / 2, d_j / 2
    for alpha, rtol in ((1.0 + 1e-9, 1e-8), (1.0, 1e-13)):
        ai, bi = spheroid_shape(alpha, d_i)
        aj, bj = spheroid_shape(alpha, d_j)
        for _ in range(40):
            r = random_unit(rng) * rng.uniform(*DELTA_RANGE) * (R_i + R_j)
            sphere = np.array(sphere_contact(tuple(r), R_i, R_j))
            out = spheroid_contact(tuple(r), tuple(random_unit(rng)),
                                   tuple(random_unit(rng)), (ai, bi), (aj, bj), 0.5,
                                   TOLERANCE)
            assert abs(out[0] - sphere[0]) <= rtol * sphere[0]
            assert np.allclose(out[1:4], sphere[1:4], rtol=0,
                               atol=rtol * np.linalg.norm(sphere[1:4]))
            assert np.allclose(out[4:7], sphere[4:7], rtol=0,
                               atol=rtol * np.linalg.norm(sphere[4:7]))
            # lam* = R_i / (R_i + R_j): the contact point divides r as R_i : R_j
            assert abs(out[7] - R_i / (R_i + R_j)) <= 1e-8


def test_sphere_closed_form():
    """sphere_contact: delta = |r|/(R_i+R_j), grad = r/(|r|(R_i+R_j)), and the
    contact point divides r in the ratio R_i : R_j."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        R_i, R_j = rng.choice([0.5, 0.7], size=2)
        r = random_unit(rng) * rng.uniform(0.1, 2.0)
        out = np.array(sphere_contact(tuple(r), R_i, R_j))
        dist = np.linalg.norm(r)
        assert out[0] == pytest.approx(dist / (R_i + R_j), rel=1e-15)
        assert np.allclose(out[1:4], r / (dist * (R_i + R_j)), rtol=1e-15, atol=0)
        assert np.allclose(out[4:7], R_i / (R_i + R_j) * r, rtol=1e-15, atol=0)


@pytest.mark.parametrize("distance", [0.0, 1e-300, 1e-200, 1e-160, 1e-100, 1e-12])
def test_coincident_and_nearly_coincident_centres(distance):
    """r = 0 and tiny |r| give finite output (no NaN, no inf), 0 <= delta <= tiny.

    Down to |r| ~ 1e-150 (|r|^2 still a normal float) delta must still obey
    homogeneity, delta = |r| delta(r/|r|); below that |r|^2 underflows and the
    solver falls back to the coincident-centre answer or a few-digit result."""
    rng = np.random.default_rng(13)
    for _ in range(20):
        pair = random_pair(rng)
        n = pair["r"] / np.linalg.norm(pair["r"])
        for lam_start in (0.5, 1e-12, 1.0):
            out = solve(dict(pair, r=distance * n), lam_start=lam_start)
            assert all(math.isfinite(v) for v in out)
            assert 0.0 <= out[0] <= 10 * distance / min(pair["bi"], pair["bj"])
            assert 0.0 <= out[7] <= 1.0
            assert out[8] < MAX_NEWTON_ITERATIONS
            if distance == 0.0:
                assert out[0] == 0.0 and out[1:7] == (0.0,) * 6
            if distance >= 1e-100:
                unit_delta = pair["delta_ref"] / np.linalg.norm(pair["r"])
                assert abs(out[0] - distance * unit_delta) <= 1e-10 * distance * unit_delta


def test_iteration_count(pairs):
    """Cold start (lam = 0.5): every solve converges well before the cap and
    the typical count is small (Newton, quadratic). Starts at the ends of
    [0, 1] also converge. Warm start from the converged lam*: 1-2 iterations."""
    cold = np.array([solve(pair)[8] for pair in pairs])
    assert cold.max() < 20 < MAX_NEWTON_ITERATIONS
    assert cold.mean() < 8
    for pair in pairs:
        for lam_start in (0.0, 1.0):
            out = solve(pair, lam_start=lam_start)
            assert out[8] < MAX_NEWTON_ITERATIONS
            assert abs(out[0] - pair["delta_ref"]) <= DELTA_RTOL * pair["delta_ref"]
        lam = solve(pair)[7]
        warm = solve(pair, lam_start=lam)
        assert warm[8] <= 2
        assert abs(warm[0] - pair["delta_ref"]) <= DELTA_RTOL * pair["delta_ref"]


unit_components = st.floats(-1.0, 1.0, allow_nan=False)
vectors = st.tuples(unit_components, unit_components, unit_components).filter(
    lambda v: np.linalg.norm(v) > 1e-3)


@given(ui=vectors, uj=vectors, direction=vectors,
       alpha_i=st.floats(1.001, 4.0), alpha_j=st.floats(1.001, 4.0),
       d_i=st.sampled_from([1.0, 1.4]), d_j=st.sampled_from([1.0, 1.4]),
       target=st.floats(*DELTA_RANGE), log_scale=st.floats(-3.0, 3.0),
       rotation=st.tuples(unit_components, unit_components, unit_components))
def test_contact_properties(ui, uj, direction, alpha_i, alpha_j, d_i, d_j, target,
                            log_scale, rotation):
    """Property test over shapes, orientations and distances of checks (1)-(4):
    reference agreement, exchange symmetry, homogeneity and rotation
    invariance, envelope and contact-point identities."""
    pair = make_pair(ui, uj, direction, alpha_i, alpha_j, d_i, d_j, target)
    check_against_reference(pair)
    check_symmetry(pair)
    check_homogeneity_and_rotation(pair, 10.0 ** log_scale,
                                   Rotation.from_rotvec(np.pi * np.array(rotation)))
    check_envelope_and_contact_point(pair)


def test_early_exit_only_for_pairs_that_do_not_overlap(pairs):
    """With ``reject_at = 1`` (as the force kernels call it) a pair in
    contact gets the same geometry as the full solve, to the solver
    tolerance; a pair out of contact may stop early, but then reports a
    ``delta`` that is a lower bound of the true one and still ``>= 1``."""
    seen_early_exit = 0
    for pair in pairs:
        exact = np.array(solve(pair))
        screened = np.array(spheroid_contact(
            tuple(pair["r"]), tuple(pair["ui"]), tuple(pair["uj"]), (pair["ai"], pair["bi"]),
            (pair["aj"], pair["bj"]), 0.5, TOLERANCE, 1.0))
        if pair["delta_ref"] < 1.0:
            assert screened[0] < 1.0
            assert np.allclose(screened[:8], exact[:8], rtol=1e-9, atol=1e-12)
        else:
            assert 1.0 <= screened[0] <= pair["delta_ref"] * (1 + DELTA_RTOL)
            seen_early_exit += screened[8] < exact[8]
    assert seen_early_exit > 0


def centre_line_separates(pair):
    return separated_along_centre_line(tuple(pair["r"]), tuple(pair["ui"]),
                                       tuple(pair["uj"]), (pair["ai"], pair["bi"]),
                                       (pair["aj"], pair["bj"]))


def test_centre_line_plane_never_separates_an_overlapping_pair(pairs):
    """The plane test that lets the force loop skip a solve only ever says
    "apart" for pairs whose reference ``delta`` is at least 1, and it does
    say so for a good share of the pairs that are apart."""
    rng = np.random.default_rng(5)
    # Pairs just inside and just outside contact, where a wrong test shows.
    near = []
    for _ in range(200):
        alpha_i, alpha_j = np.exp(rng.uniform(0.0, math.log(4.0), size=2))
        d_i, d_j = rng.choice([1.0, 1.4], size=2)
        near.append(make_pair(random_unit(rng), random_unit(rng), random_unit(rng),
                              alpha_i, alpha_j, d_i, d_j, rng.uniform(0.99, 1.01)))
    apart = separated = 0
    for pair in pairs + near:
        if centre_line_separates(pair):
            assert pair["delta_ref"] >= 1.0 - 1e-12
            separated += 1
        apart += pair["delta_ref"] >= 1.0
    assert separated >= 0.3 * apart


@pytest.mark.parametrize("alpha_i, alpha_j", [(1.0, 1.0), (2.5, 2.5), (1.02, 2.5)])
@pytest.mark.parametrize("layout", ["tip to tip", "side by side", "crossed", "T"])
def test_centre_line_plane_is_exact_where_it_is_the_contact_normal(alpha_i, alpha_j,
                                                                   layout):
    """Where the centre line is normal to both surfaces at the touching point
    (spheres; axes parallel or perpendicular to ``r``), the test decides
    contact exactly: apart at ``delta = 1 + 1e-9``, not at ``1 - 1e-9``."""
    rng = np.random.default_rng(8)
    u = random_unit(rng)
    p = perpendicular(u, rng)
    q = np.cross(u, p)
    ui, uj, n = {"tip to tip": (u, u, u), "side by side": (u, u, p),
                 "crossed": (u, p, q), "T": (u, p, u)}[layout]
    for target, expected in ((1.0 + 1e-9, True), (1.0 - 1e-9, False)):
        pair = make_pair(ui, uj, n, alpha_i, alpha_j, 1.0, 1.4, target)
        assert centre_line_separates(pair) == expected, (target, pair["delta_ref"])



def test_window_solve_gives_the_bits_of_the_scalar_solve(pairs):
    """``spheroid_contact_window`` (two Newton iterations without a branch,
    in vector lanes) gives, for every pair it settles, bit for bit what
    ``spheroid_contact`` gives (with the force pass's early exit at
    ``delta >= 1``), and leaves to it only the pairs that need more: over
    the random and special pairs, warm-started at their ``lam*`` (as in a
    run), a little off it, far off it and at 0.5, and coincident centres."""
    starts = [0.0, 1e-7, 1e-4, 0.1]
    rng = np.random.default_rng(5)
    cases = []
    for pair in pairs:
        for offset in starts:
            lam_start = float(np.clip(pair["lam_ref"] + offset * rng.normal(), 0.0, 1.0))
            cases.append((pair, lam_start))
        cases.append((pair, 0.5))
    cases.append((dict(pairs[0], r=np.zeros(3)), 0.5))
    count = len(cases)
    window = np.zeros((WINDOW_INPUT_ROWS, count))
    for m, (pair, lam_start) in enumerate(cases):
        window[WINDOW_SEPARATION:WINDOW_SEPARATION + 3, m] = pair["r"]
        window[WINDOW_AXIS_I:WINDOW_AXIS_I + 3, m] = pair["ui"]
        window[WINDOW_AXIS_J:WINDOW_AXIS_J + 3, m] = pair["uj"]
        window[WINDOW_SHAPE_I:WINDOW_SHAPE_I + 2, m] = pair["ai"], pair["bi"]
        window[WINDOW_SHAPE_J:WINDOW_SHAPE_J + 2, m] = pair["aj"], pair["bj"]
        window[WINDOW_LAM_START, m] = lam_start
    result = np.full(WINDOW_RESULTS * count, np.nan)
    outcome = np.full(count, -1, dtype=np.int64)
    spheroid_contact_window(window, count, TOLERANCE, 1.0, result, outcome)
    settled = 0
    for m, (pair, lam_start) in enumerate(cases):
        scalar = spheroid_contact(tuple(pair["r"]), tuple(pair["ui"]), tuple(pair["uj"]),
                                  (pair["ai"], pair["bi"]), (pair["aj"], pair["bj"]),
                                  lam_start, TOLERANCE, 1.0)
        if outcome[m] == 0:
            assert scalar[8] != 1 or np.all(pair["r"] == 0.0)
            continue
        settled += 1
        lanes = result[WINDOW_RESULTS * m:WINDOW_RESULTS * (m + 1)]
        assert np.array_equal(lanes.view(np.int64),
                              np.array(scalar[:8]).view(np.int64)), m
        assert outcome[m] == scalar[8] in (1, 2)
    assert outcome[-1] == 0  # coincident centres: the scalar solve's case
    # A run's warm starts: nearly all settled by the lanes.
    warm = [m for m, (pair, lam_start) in enumerate(cases)
            if abs(lam_start - pair["lam_ref"]) <= 1e-6]
    assert np.mean(outcome[warm] > 0) > 0.9
    assert settled > count / 2


def test_a_window_padded_to_whole_vectors_gives_its_pairs_the_same_bits(pairs):
    """``pad_window`` fills the columns up to the next multiple of
    ``WINDOW_VECTOR`` with copies of the first pair where two or more are
    left past a whole vector (one is left as it is), and the padded solve
    gives the real pairs, bit for bit, what the solve of exactly those pairs
    gives (whose last ones run in the loop's scalar remainder)."""
    count = min(len(pairs), 3 * WINDOW_VECTOR) - 3
    assert count % WINDOW_VECTOR != 0 and count > WINDOW_VECTOR
    columns = -(-count // WINDOW_VECTOR) * WINDOW_VECTOR
    window = np.full((WINDOW_INPUT_ROWS, columns), np.nan)
    for m, pair in enumerate(pairs[:count]):
        window[WINDOW_SEPARATION:WINDOW_SEPARATION + 3, m] = pair["r"]
        window[WINDOW_AXIS_I:WINDOW_AXIS_I + 3, m] = pair["ui"]
        window[WINDOW_AXIS_J:WINDOW_AXIS_J + 3, m] = pair["uj"]
        window[WINDOW_SHAPE_I:WINDOW_SHAPE_I + 2, m] = pair["ai"], pair["bi"]
        window[WINDOW_SHAPE_J:WINDOW_SHAPE_J + 2, m] = pair["aj"], pair["bj"]
        window[WINDOW_LAM_START, m] = pair["lam_ref"]
    exact = np.ascontiguousarray(window[:, :count])
    assert pad_window(window, 0) == 0
    assert pad_window(window, WINDOW_VECTOR) == WINDOW_VECTOR
    assert pad_window(window, WINDOW_VECTOR + 1) == WINDOW_VECTOR + 1
    assert np.isnan(window[:, count:]).all()  # nothing written past a whole vector
    padded = pad_window(window, count)
    assert padded == columns
    assert np.array_equal(window[:, count:], np.repeat(window[:, :1], columns - count, axis=1))
    solved = []
    for columns_given, solve_count in ((exact, count), (window, padded)):
        result = np.full(WINDOW_RESULTS * solve_count, np.nan)
        outcome = np.full(solve_count, -1, dtype=np.int64)
        spheroid_contact_window(columns_given, solve_count, TOLERANCE, 1.0, result, outcome)
        solved.append((result[:WINDOW_RESULTS * count], outcome[:count]))
    assert np.array_equal(solved[0][0].view(np.int64), solved[1][0].view(np.int64))
    assert np.array_equal(solved[0][1], solved[1][1])
