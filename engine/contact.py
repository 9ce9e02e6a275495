"""Contact geometry of two particles: the Perram–Wertheim scale factor.

Every function here works on one pair, given its separation ``r = r_j - r_i``
(already the Lees–Edwards minimum image) and the particles' shapes. Vectors
travel as 3-tuples of floats (``r``, the unit axes ``u_i``, ``u_j``), a
spheroid's shape as the tuple ``(a, b)`` of its semi-axes; the functions
return plain tuples of floats. numba keeps all of it in registers: the tuples
cost no speed and change no operation (the same products meet the same
additions, so ``engine.fusion`` fuses them as before: the same bits).

Spheroid ``i`` has semi-axes ``a_i`` (along the unit symmetry axis ``u_i``) and
``b_i`` (twice, perpendicular to it). Its shape matrix in inverse form is

    A_i^-1 = b_i^2 I + (a_i^2 - b_i^2) u_i u_i^T .

With ``G(lam) = (1 - lam) A_i^-1 + lam A_j^-1`` the Perram–Wertheim contact
function is

    F(lam) = lam (1 - lam) r . G(lam)^-1 r ,     F_ij = max_{lam in [0,1]} F(lam),

and the overlap scale factor is ``delta = sqrt(F_ij)``: both particles scaled by
``delta`` about their centres just touch; ``delta < 1`` means overlap.

At the maximiser ``lam*``, with ``x = G(lam*)^-1 r``:

* ``grad_r delta = lam* (1 - lam*) x / delta``  (envelope theorem: the
  derivative of ``F`` with respect to ``lam`` vanishes at ``lam*``, so only the
  explicit ``r``-dependence counts);
* contact point relative to ``r_i``: ``(1 - lam*) A_i^-1 x``;
* the contact normal is along ``x``.

Tests: ``tests/test_contact.py`` (reference maximisation, symmetry,
homogeneity, rotation invariance, sphere limit) and ``tests/test_forces.py``
(forces and torques are minus the gradient of the pair energy).
"""
import numpy as np

from .jit import kernel

#: Iteration cap of the safeguarded Newton solve. Bisection alone halves the
#: bracket each step, so 60 iterations reach machine precision from any start.
MAX_NEWTON_ITERATIONS = 60

#: After a Newton step no longer than this, the next iterate's stopping test
#: uses the previous ``F''`` (which changed by ``O(step)``) and saves a solve.
CURVATURE_REUSE_STEP = 1e-3


@kernel(inline="always")
def sphere_contact(r, radius_i, radius_j):
    """Closed form for two spheres of radii ``R_i``, ``R_j`` at separation
    ``r`` (a 3-tuple).

    ``delta = |r| / (R_i + R_j)``, ``grad_r delta = r / (|r| (R_i + R_j))`` and
    the contact point divides ``r`` in the ratio ``R_i : R_j``.

    Returns ``(delta, grad_x, grad_y, grad_z, arm_x, arm_y, arm_z)`` where
    ``arm`` is the contact point relative to the centre of ``i``. Coincident
    centres give ``delta = 0`` and a zero gradient (finite, no NaN).
    """
    rx, ry, rz = r
    inv_sigma = 1.0 / (radius_i + radius_j)
    dist = np.sqrt(rx * rx + ry * ry + rz * rz)
    delta = dist * inv_sigma
    fraction_i = radius_i * inv_sigma
    if dist > 0.0:
        inv = inv_sigma / dist
        return (delta, rx * inv, ry * inv, rz * inv,
                fraction_i * rx, fraction_i * ry, fraction_i * rz)
    return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@kernel(inline="always")
def separated_along_centre_line(r, u_i, u_j, shape_i, shape_j):
    """Whether the plane normal to the centre line ``r`` separates the two
    spheroids (then ``delta >= 1``), without a solve. ``r``, ``u_i``,
    ``u_j`` are 3-tuples, ``shape_k = (a_k, b_k)`` the semi-axes.

    The extent of spheroid ``k`` along a unit vector ``n`` is its support
    function ``h_k(n) = sqrt(n . A_k^-1 n) = sqrt(b_k^2 + e_k (u_k . n)^2)``
    with ``e_k = a_k^2 - b_k^2``. Along ``n = r / |r|`` the projections are
    ``[-h_i, h_i]`` and ``[|r| - h_j, |r| + h_j]``; they do not overlap when
    ``|r| >= h_i + h_j``. With ``H_k = r^2 h_k^2 = b_k^2 r^2 + e_k (u_k . r)^2``
    that is ``r^2 >= sqrt(H_i) + sqrt(H_j)``, and squared (both sides are
    positive) ``D = r^4 - H_i - H_j >= 0`` and ``D^2 >= 4 H_i H_j``: a few
    products, no division and no square root.

    The test is one-sided: ``True`` proves the pair apart, ``False`` says
    nothing (a separating plane may have another normal). It is exact for
    spheres and for spheroids whose axes are parallel or perpendicular to
    ``r``. In the sheared steady state at ``alpha = 2``, ``phi = 0.65`` it
    settles 83 % of the pairs that overlap as bounding spheres but are apart.

    Tests: ``tests/test_contact.py`` (never true for an overlapping pair, exact
    in those limits).
    """
    rx, ry, rz = r
    uix, uiy, uiz = u_i
    ujx, ujy, ujz = u_j
    semi_major_i, semi_minor_i = shape_i
    semi_major_j, semi_minor_j = shape_j
    r2 = rx * rx + ry * ry + rz * rz
    on_i = uix * rx + uiy * ry + uiz * rz
    on_j = ujx * rx + ujy * ry + ujz * rz
    bi2 = semi_minor_i * semi_minor_i
    bj2 = semi_minor_j * semi_minor_j
    extent_i = bi2 * r2 + (semi_major_i * semi_major_i - bi2) * on_i * on_i
    extent_j = bj2 * r2 + (semi_major_j * semi_major_j - bj2) * on_j * on_j
    gap = r2 * r2 - extent_i - extent_j
    # ``&``, not ``and``: no branch, so that a screening loop has none.
    return (gap >= 0.0) & (gap * gap >= 4.0 * extent_i * extent_j)


@kernel(inline="always")
def _solve_shape_system(v, u_i, u_j, g, cos_ij):
    """Solve ``G y = v`` for ``G = iso I + aniso_i u_i u_i^T + aniso_j u_j u_j^T``,
    ``g = (iso, aniso_i, aniso_j)``, ``cos_ij = u_i . u_j``; returns ``y``
    (a 3-tuple).

    Woodbury with ``U = [u_i u_j]``, ``D = diag(aniso_i, aniso_j)``:
    ``G^-1 = (I - U (iso I + D U^T U)^-1 D U^T) / iso``; only a 2x2 system is
    solved, and it stays regular when ``D`` is singular (at ``lam = 0`` or 1).
    """
    vx, vy, vz = v
    uix, uiy, uiz = u_i
    ujx, ujy, ujz = u_j
    iso, aniso_i, aniso_j = g
    vi = uix * vx + uiy * vy + uiz * vz
    vj = ujx * vx + ujy * vy + ujz * vz
    m11 = iso + aniso_i
    m12 = aniso_i * cos_ij
    m21 = aniso_j * cos_ij
    m22 = iso + aniso_j
    rhs1 = aniso_i * vi
    rhs2 = aniso_j * vj
    # One division for both 1/iso and 1/det (they sit on the solve's
    # critical path, which Newton's iterations repeat).
    det = m11 * m22 - m12 * m21
    inv_both = 1.0 / (det * iso)
    inv_det = iso * inv_both
    inv_iso = det * inv_both
    c1 = (m22 * rhs1 - m12 * rhs2) * inv_det
    c2 = (m11 * rhs2 - m21 * rhs1) * inv_det
    return ((vx - c1 * uix - c2 * ujx) * inv_iso,
            (vy - c1 * uiy - c2 * ujy) * inv_iso,
            (vz - c1 * uiz - c2 * ujz) * inv_iso)


@kernel(inline="always")
def _contact_function_value(lam, r, pair):
    """``F(lam)`` and ``x = G(lam)^-1 r`` (one 2x2 solve); ``pair`` is the
    tuple ``(u_i, u_j, b_i^2, b_j^2, e_i, e_j, u_i . u_j)`` of
    ``spheroid_contact`` (``e_k = a_k^2 - b_k^2``).

    With ``iso = (1 - lam) b_i^2 + lam b_j^2``, ``aniso_i = (1 - lam) e_i``,
    ``aniso_j = lam e_j``: ``G(lam) = iso I + aniso_i u_i u_i^T + aniso_j
    u_j u_j^T``. Returns ``(f, h, x, g)`` with ``h = r . x`` and ``g = (iso,
    aniso_i, aniso_j)``, which describes ``G(lam)`` for a further solve."""
    u_i, u_j, bi2, bj2, ei, ej, cos_ij = pair
    rx, ry, rz = r
    iso = (1.0 - lam) * bi2 + lam * bj2
    aniso_i = (1.0 - lam) * ei
    aniso_j = lam * ej
    g = (iso, aniso_i, aniso_j)
    xx, xy, xz = _solve_shape_system(r, u_i, u_j, g, cos_ij)
    h = rx * xx + ry * xy + rz * xz
    return lam * (1.0 - lam) * h, h, (xx, xy, xz), g


@kernel(inline="always")
def _contact_function_slope(lam, h, x, pair):
    """``F'(lam)`` from ``x`` (no solve), and ``s = G' x`` for ``F''``
    (``pair`` as in ``_contact_function_value``).

    With ``h = r . G^-1 r`` and ``G' = A_j^-1 - A_i^-1``: ``h' = -x . G' x``
    and ``F' = (1 - 2 lam) h + lam (1 - lam) h'``. Returns ``(F', h', s,
    u_i . x)``."""
    u_i, u_j, bi2, bj2, ei, ej, _ = pair
    xx, xy, xz = x
    uix, uiy, uiz = u_i
    ujx, ujy, ujz = u_j
    x_on_ui = uix * xx + uiy * xy + uiz * xz
    x_on_uj = ujx * xx + ujy * xy + ujz * xz
    dbb = bj2 - bi2
    sx = dbb * xx + ej * x_on_uj * ujx - ei * x_on_ui * uix
    sy = dbb * xy + ej * x_on_uj * ujy - ei * x_on_ui * uiy
    sz = dbb * xz + ej * x_on_uj * ujz - ei * x_on_ui * uiz
    dh = -(xx * sx + xy * sy + xz * sz)
    df = (1.0 - 2.0 * lam) * h + lam * (1.0 - lam) * dh
    return df, dh, (sx, sy, sz), x_on_ui


@kernel(inline="always")
def _contact_function_curvature(lam, h, dh, s, pair, g):
    """``F''(lam)`` (a second solve): ``h'' = 2 s . G^-1 s`` with ``s = G' x``
    (``G'' = 0``), so ``F'' = -2 h + 2 (1 - 2 lam) h' + lam (1 - lam) h''``
    (``pair`` as in ``_contact_function_value``, ``g`` its ``G(lam)``)."""
    u_i, u_j, _, _, _, _, cos_ij = pair
    sx, sy, sz = s
    zx, zy, zz = _solve_shape_system(s, u_i, u_j, g, cos_ij)
    d2h = 2.0 * (sx * zx + sy * zy + sz * zz)
    return -2.0 * h + 2.0 * (1.0 - 2.0 * lam) * dh + lam * (1.0 - lam) * d2h


@kernel(inline="always")
def _pair_constants(u_i, u_j, shape_i, shape_j):
    """The tuple ``(u_i, u_j, b_i^2, b_j^2, e_i, e_j, u_i . u_j)`` the
    functions below take as ``pair`` (``e_k = a_k^2 - b_k^2``)."""
    uix, uiy, uiz = u_i
    ujx, ujy, ujz = u_j
    semi_major_i, semi_minor_i = shape_i
    semi_major_j, semi_minor_j = shape_j
    bi2 = semi_minor_i * semi_minor_i
    bj2 = semi_minor_j * semi_minor_j
    ei = semi_major_i * semi_major_i - bi2
    ej = semi_major_j * semi_major_j - bj2
    cos_ij = uix * ujx + uiy * ujy + uiz * ujz
    return (u_i, u_j, bi2, bj2, ei, ej, cos_ij)


@kernel(inline="always")
def _contact_geometry(lam, f, x, x_on_ui, pair):
    """The result of a converged solve at ``lam`` (``f = F(lam)``, ``x =
    G(lam)^-1 r``, ``x_on_ui = u_i . x``): ``(delta, grad_x, grad_y, grad_z,
    arm_x, arm_y, arm_z)`` with ``delta = sqrt(f)``, ``grad_r delta = lam (1 -
    lam) x / delta`` and the arm ``(1 - lam) A_i^-1 x`` (module docstring)."""
    u_i, _, bi2, _, ei, _, _ = pair
    uix, uiy, uiz = u_i
    xx, xy, xz = x
    delta = np.sqrt(max(f, 0.0))
    w = lam * (1.0 - lam)
    scale = w / delta
    g = scale if delta > 0.0 else 0.0
    # Contact point: (1 - lam) A_i^-1 x = (1 - lam) (b_i^2 x + e_i (u_i . x) u_i)
    one_minus = 1.0 - lam
    arm_x = one_minus * (bi2 * xx + ei * x_on_ui * uix)
    arm_y = one_minus * (bi2 * xy + ei * x_on_ui * uiy)
    arm_z = one_minus * (bi2 * xz + ei * x_on_ui * uiz)
    return delta, g * xx, g * xy, g * xz, arm_x, arm_y, arm_z


@kernel(inline="always")
def spheroid_contact(r, u_i, u_j, shape_i, shape_j, lam_start, tolerance,
                     reject_at=np.inf):
    """Perram–Wertheim contact of two spheroids by safeguarded Newton on ``F'``:
    separation ``r`` and unit axes ``u_i``, ``u_j`` (3-tuples), semi-axes
    ``shape_k = (a_k, b_k)``.

    ``F'(0) = h(0) > 0`` and ``F'(1) = -h(1) < 0``, so ``[0, 1]`` brackets the
    root; the bracket shrinks with the sign of ``F'`` at every iterate. A
    Newton step ``-F'/F''`` that leaves the bracket (or a non-concave
    ``F''``) is replaced by bisection. The iteration stops when the Newton
    step is below ``tolerance`` in ``lam``; the error of ``lam*`` is then about
    that step, the error of ``delta`` second order in it.

    Cost: each iterate needs one 2x2 solve for ``F`` and ``F'`` and a second
    one for ``F''``. The second is skipped when the step estimated with the
    previous iterate's ``F''`` is already below ``tolerance`` (after a Newton
    step shorter than ``CURVATURE_REUSE_STEP``, ``F''`` has changed only by
    ``O(step)``), so a warm-started pair usually costs
    three solves.

    Early exit: every ``F(lam)`` is a lower bound of ``F_ij = max F``, so as
    soon as an iterate has ``F(lam) >= reject_at`` the pair is known to have
    ``delta^2 >= reject_at`` and the solve stops. With ``reject_at = 1`` a
    pair that does not overlap costs one solve (the warm start is close to
    ``lam*``); the result then has ``delta = sqrt(F(lam))`` (a lower bound),
    a zero gradient and arm, and ``lam = lam_start``. Pass ``np.inf`` for
    the exact ``delta`` of any pair.

    ``lam_start`` warm-starts the solve (the pair's ``lam*`` from the previous
    force evaluation).

    Returns ``(delta, grad_x, grad_y, grad_z, arm_x, arm_y, arm_z, lam,
    iterations)``; ``arm`` is the contact point relative to the centre of
    ``i``; ``lam`` is the value the geometry was computed at (within
    ``tolerance`` of ``lam*``), the next warm start. Coincident centres give
    ``delta = 0`` with a zero gradient.

    Tests: ``tests/test_contact.py`` (against a 40-digit reference, early
    exit only for non-overlapping pairs, iteration counts).
    """
    rx, ry, rz = r
    pair = _pair_constants(u_i, u_j, shape_i, shape_j)
    if rx * rx + ry * ry + rz * rz == 0.0:
        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, lam_start, 0)

    lo = 0.0
    hi = 1.0
    lam = min(max(lam_start, 1e-12), 1.0 - 1e-12)
    iterations = 0
    curvature = 0.0  # F'' of the previous iterate; 0 until one is known
    while True:
        iterations += 1
        f, h, x, g = _contact_function_value(lam, r, pair)
        if f >= reject_at:
            return (np.sqrt(f), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, lam_start, iterations)
        df, dh, s, x_on_ui = _contact_function_slope(lam, h, x, pair)
        if df > 0.0:
            lo = lam
        else:
            hi = lam
        if curvature < 0.0 and abs(df) <= tolerance * -curvature:
            break
        curvature = _contact_function_curvature(lam, h, dh, s, pair, g)
        if curvature < 0.0:
            step = -df / curvature
        else:
            step = np.inf
        if abs(step) <= tolerance or iterations >= MAX_NEWTON_ITERATIONS \
                or hi - lo <= tolerance:
            break
        trial = lam + step
        if not (lo < trial < hi):
            trial = 0.5 * (lo + hi)
            curvature = 0.0
        elif abs(step) > CURVATURE_REUSE_STEP:
            curvature = 0.0
        lam = trial

    delta, gx, gy, gz, arm_x, arm_y, arm_z = _contact_geometry(lam, f, x, x_on_ui, pair)
    return (delta, gx, gy, gz, arm_x, arm_y, arm_z, lam, iterations)


@kernel(inline="always")
def spheroid_contact_two_steps(r, u_i, u_j, shape_i, shape_j, lam_start, tolerance,
                               reject_at):
    """``spheroid_contact`` for a warm-started pair, without a branch:
    exactly its first two iterations, computed whatever happens, and the
    outcome chosen by selects. Returns ``(done, delta, grad_x, grad_y,
    grad_z, arm_x, arm_y, arm_z, lam, iterations)``: when ``done`` the rest
    is bit for bit ``spheroid_contact``'s result; when not (the solve needs a
    third iteration, a second curvature or bisection, or the centres
    coincide) call ``spheroid_contact``.

    Why: a pair in the sheared steady state ends after one or two iterations
    (the iteration counts of docs/performance.md), a coin toss a branch
    predictor loses about half the time, and one solve is a chain of
    dependent operations. Without branches, the solves of consecutive pairs
    (``forces.block_forces`` passes a window of them) overlap in the core
    and may share vector lanes; the work of the iteration a pair did not
    need is the price.

    The two iterations, as ``spheroid_contact`` does them from ``lam0``:
    iteration 1 computes ``F``, ``F'`` and ``F''`` at ``lam0``; it returns
    early when ``F >= reject_at``, or stops when the Newton step
    ``-F'/F''`` is below ``tolerance`` (or the bracket is); else it moves to
    ``lam1`` (Newton, or bisection when the step leaves the bracket) and
    keeps ``F''`` if the step was at most ``CURVATURE_REUSE_STEP``.
    Iteration 2 computes ``F`` and ``F'`` at ``lam1``; it returns early when
    ``F >= reject_at``, or stops when the kept ``F''`` puts the step below
    ``tolerance``.

    ``reject_at`` must be positive (the force pass gives 1).

    Tests: ``tests/test_contact.py`` (the same bits as ``spheroid_contact``
    wherever ``done``, over random pairs of every kind).
    """
    # Every ternary below chooses between values already computed: so LLVM
    # makes it a select, not a branch.
    rx, ry, rz = r
    pair = _pair_constants(u_i, u_j, shape_i, shape_j)
    lam0 = min(max(lam_start, 1e-12), 1.0 - 1e-12)
    # Iteration 1.
    f1, h1, x1, g1 = _contact_function_value(lam0, r, pair)
    df1, dh1, s1, x_on_ui1 = _contact_function_slope(lam0, h1, x1, pair)
    rising = df1 > 0.0
    lo = lam0 if rising else 0.0
    hi = 1.0 if rising else lam0
    curvature = _contact_function_curvature(lam0, h1, dh1, s1, pair, g1)
    concave = curvature < 0.0
    newton_step = -df1 / curvature
    step = newton_step if concave else np.inf
    stop1 = (abs(step) <= tolerance) | (hi - lo <= tolerance)
    trial = lam0 + step
    inside = (lo < trial) & (trial < hi)
    midpoint = 0.5 * (lo + hi)
    lam1 = trial if inside else midpoint
    kept = inside & (abs(step) <= CURVATURE_REUSE_STEP)
    # Iteration 2.
    f2, h2, x2, _ = _contact_function_value(lam1, r, pair)
    df2, _, _, x_on_ui2 = _contact_function_slope(lam1, h2, x2, pair)
    stop2 = kept & concave & (abs(df2) <= tolerance * -curvature)

    early1 = f1 >= reject_at
    early2 = f2 >= reject_at
    first_iterate = early1 | stop1
    lam = lam0 if first_iterate else lam1
    f = f1 if first_iterate else f2
    x1x, x1y, x1z = x1
    x2x, x2y, x2z = x2
    x = (x1x if first_iterate else x2x, x1y if first_iterate else x2y,
         x1z if first_iterate else x2z)
    x_on_ui = x_on_ui1 if first_iterate else x_on_ui2
    delta, gx, gy, gz, arm_x, arm_y, arm_z = _contact_geometry(lam, f, x, x_on_ui, pair)
    early = early1 | ((not stop1) & early2)
    done = early1 | stop1 | early2 | stop2
    done = done & (rx * rx + ry * ry + rz * rz != 0.0)
    # An early exit reports delta = sqrt(F) (the geometry's sqrt(max(F, 0)):
    # the same for F >= reject_at > 0) with no geometry, and keeps the warm
    # start.
    return (done, delta, 0.0 if early else gx,
            0.0 if early else gy, 0.0 if early else gz, 0.0 if early else arm_x,
            0.0 if early else arm_y, 0.0 if early else arm_z,
            lam_start if early else lam, 1 if first_iterate else 2)


#: Rows of the window ``spheroid_contact_window`` solves: pair ``m``'s
#: separation, unit axes, semi-axes and warm start are
#: ``window[WINDOW_SEPARATION + d, m]`` and so on.
(WINDOW_SEPARATION, WINDOW_AXIS_I, WINDOW_AXIS_J, WINDOW_SHAPE_I, WINDOW_SHAPE_J,
 WINDOW_LAM_START) = (0, 3, 6, 9, 11, 13)
#: Rows a window needs (the solve reads ``WINDOW_LAM_START + 1`` of them; the
#: caller may keep more of its own below this).
WINDOW_INPUT_ROWS = 14
#: Values ``spheroid_contact_window`` writes per pair: ``delta``, the
#: gradient, the arm and ``lam``, as ``spheroid_contact`` returns them.
WINDOW_RESULTS = 8


#: Pairs one vector of ``spheroid_contact_window`` holds (eight float64
#: lanes with AVX-512, two vectors of four with AVX2). The pairs after the
#: last whole vector go through LLVM's scalar remainder of the loop, each at
#: about the cost of a whole vector (Zen 5, one window, tests/window_bench.py:
#: 32 pairs 444 ns, 33 pairs 521, 39 pairs 857, 40 pairs 539), so a caller
#: fills the last vector where more than one pair is left over
#: (``pad_window``).
WINDOW_VECTOR = 8


@kernel(inline="always")
def pad_window(window, count):
    """The count of pairs to hand ``spheroid_contact_window`` for a window
    of ``count``: where two or more pairs are left past the last whole
    ``WINDOW_VECTOR``, columns ``count ..`` up to the next multiple are
    filled with copies of column 0 and that multiple is returned; otherwise
    ``count`` (one pair alone costs less in the scalar remainder than a
    vector: 33 pairs padded to 40, 574 ns, against 521 as given). The
    lanes are independent, so the copies change no other pair's bits,
    and their results are simply not read. The window needs the columns
    (test: ``test_a_window_padded_to_whole_vectors_gives_its_pairs_the_same_bits``)."""
    spare = count % WINDOW_VECTOR
    if spare < 2:
        return count
    padded = count - spare + WINDOW_VECTOR
    for m in range(count, padded):
        for row in range(WINDOW_INPUT_ROWS):
            window[row, m] = window[row, 0]
    return padded


@kernel(inline="always")
def store_window_result(result, m, solution):
    """``result[8 m .. 8 m + 7]`` = ``solution``, the ``(delta, grad_x,
    grad_y, grad_z, arm_x, arm_y, arm_z, lam)`` of pair ``m`` of a window.
    Interleaved, one pair after the other: one stream of stores LLVM groups
    into vectors, where eight rows of a 2-D array would need a run-time
    check of every row against every other (more than LLVM makes, so it
    would not vectorise ``spheroid_contact_window``)."""
    base = WINDOW_RESULTS * m
    delta, gx, gy, gz, ax, ay, az, lam = solution
    result[base] = delta
    result[base + 1] = gx
    result[base + 2] = gy
    result[base + 3] = gz
    result[base + 4] = ax
    result[base + 5] = ay
    result[base + 6] = az
    result[base + 7] = lam


@kernel(noinline=True, error_model="numpy")
def spheroid_contact_window(window, count, tolerance, reject_at, result, outcome):
    """``spheroid_contact_two_steps`` for pairs ``0 .. count - 1`` of a
    window (``window`` a float64 array with the rows ``WINDOW_*`` above, one
    column a pair): ``result[8 m .. 8 m + 7]`` gets pair ``m``'s ``(delta,
    grad_x, grad_y, grad_z, arm_x, arm_y, arm_z, lam)`` and ``outcome[m]``
    its Newton iterations (1 or 2), or 0 where the pair needs
    ``spheroid_contact`` itself (``result`` is then not its answer).

    The loop has no branch, and numba hands LLVM arrays it can check for
    overlap once (one input, one result, one outcome): LLVM vectorises it
    (8 pairs a vector with AVX-512). Each lane computes what the scalar code
    computes, operation for operation, so the bits are the same.
    """
    for m in range(count):
        (done, delta, gx, gy, gz, ax, ay, az, lam,
         iterations) = spheroid_contact_two_steps(
            (window[WINDOW_SEPARATION, m], window[WINDOW_SEPARATION + 1, m],
             window[WINDOW_SEPARATION + 2, m]),
            (window[WINDOW_AXIS_I, m], window[WINDOW_AXIS_I + 1, m],
             window[WINDOW_AXIS_I + 2, m]),
            (window[WINDOW_AXIS_J, m], window[WINDOW_AXIS_J + 1, m],
             window[WINDOW_AXIS_J + 2, m]),
            (window[WINDOW_SHAPE_I, m], window[WINDOW_SHAPE_I + 1, m]),
            (window[WINDOW_SHAPE_J, m], window[WINDOW_SHAPE_J + 1, m]),
            window[WINDOW_LAM_START, m], tolerance, reject_at)
        store_window_result(result, m, (delta, gx, gy, gz, ax, ay, az, lam))
        outcome[m] = iterations if done else 0
