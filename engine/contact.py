"""Contact geometry of two particles: the Perram–Wertheim scale factor.

Every function here works on one pair, given its separation ``r = r_j - r_i``
(already the Lees–Edwards minimum image) and the particles' shapes. They return
plain tuples of floats so that numba keeps everything in registers.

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
import numba as nb
import numpy as np

#: Iteration cap of the safeguarded Newton solve. Bisection alone halves the
#: bracket each step, so 60 iterations reach machine precision from any start.
MAX_NEWTON_ITERATIONS = 60


@nb.njit(cache=True, inline="always")
def sphere_contact(rx, ry, rz, radius_i, radius_j):
    """Closed form for two spheres of radii ``R_i``, ``R_j``.

    ``delta = |r| / (R_i + R_j)``, ``grad_r delta = r / (|r| (R_i + R_j))`` and
    the contact point divides ``r`` in the ratio ``R_i : R_j``.

    Returns ``(delta, grad_x, grad_y, grad_z, arm_x, arm_y, arm_z)`` where
    ``arm`` is the contact point relative to the centre of ``i``. Coincident
    centres give ``delta = 0`` and a zero gradient (finite, no NaN).
    """
    sigma = radius_i + radius_j
    dist = np.sqrt(rx * rx + ry * ry + rz * rz)
    delta = dist / sigma
    fraction_i = radius_i / sigma
    if dist > 0.0:
        inv = 1.0 / (dist * sigma)
        return (delta, rx * inv, ry * inv, rz * inv,
                fraction_i * rx, fraction_i * ry, fraction_i * rz)
    return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@nb.njit(cache=True, inline="always")
def _solve_shape_system(vx, vy, vz, uix, uiy, uiz, ujx, ujy, ujz,
                        iso, aniso_i, aniso_j, cos_ij):
    """Solve ``G y = v`` for ``G = iso I + aniso_i u_i u_i^T + aniso_j u_j u_j^T``.

    Woodbury with ``U = [u_i u_j]``, ``D = diag(aniso_i, aniso_j)``:
    ``G^-1 = (I - U (iso I + D U^T U)^-1 D U^T) / iso``; only a 2x2 system is
    solved, and it stays regular when ``D`` is singular (at ``lam = 0`` or 1).
    """
    vi = uix * vx + uiy * vy + uiz * vz
    vj = ujx * vx + ujy * vy + ujz * vz
    m11 = iso + aniso_i
    m12 = aniso_i * cos_ij
    m21 = aniso_j * cos_ij
    m22 = iso + aniso_j
    rhs1 = aniso_i * vi
    rhs2 = aniso_j * vj
    det = m11 * m22 - m12 * m21
    c1 = (m22 * rhs1 - m12 * rhs2) / det
    c2 = (m11 * rhs2 - m21 * rhs1) / det
    inv_iso = 1.0 / iso
    return ((vx - c1 * uix - c2 * ujx) * inv_iso,
            (vy - c1 * uiy - c2 * ujy) * inv_iso,
            (vz - c1 * uiz - c2 * ujz) * inv_iso)


@nb.njit(cache=True, inline="always")
def _contact_function_derivatives(lam, rx, ry, rz, uix, uiy, uiz, ujx, ujy, ujz,
                                  bi2, bj2, ei, ej, cos_ij):
    """``F(lam)``, ``F'(lam)``, ``F''(lam)`` and ``x = G^-1 r`` at one ``lam``.

    With ``h = r . G^-1 r`` and ``G' = A_j^-1 - A_i^-1``:
    ``h' = -x . G' x`` and ``h'' = 2 (G' x) . G^-1 (G' x)``, so
    ``F' = (1 - 2 lam) h + lam (1 - lam) h'`` and
    ``F'' = -2 h + 2 (1 - 2 lam) h' + lam (1 - lam) h''``.
    """
    iso = (1.0 - lam) * bi2 + lam * bj2
    aniso_i = (1.0 - lam) * ei
    aniso_j = lam * ej
    xx, xy, xz = _solve_shape_system(rx, ry, rz, uix, uiy, uiz, ujx, ujy, ujz,
                                     iso, aniso_i, aniso_j, cos_ij)
    h = rx * xx + ry * xy + rz * xz
    x_on_ui = uix * xx + uiy * xy + uiz * xz
    x_on_uj = ujx * xx + ujy * xy + ujz * xz
    # s = G' x
    dbb = bj2 - bi2
    sx = dbb * xx + ej * x_on_uj * ujx - ei * x_on_ui * uix
    sy = dbb * xy + ej * x_on_uj * ujy - ei * x_on_ui * uiy
    sz = dbb * xz + ej * x_on_uj * ujz - ei * x_on_ui * uiz
    dh = -(xx * sx + xy * sy + xz * sz)
    zx, zy, zz = _solve_shape_system(sx, sy, sz, uix, uiy, uiz, ujx, ujy, ujz,
                                     iso, aniso_i, aniso_j, cos_ij)
    d2h = 2.0 * (sx * zx + sy * zy + sz * zz)
    w = lam * (1.0 - lam)
    f = w * h
    df = (1.0 - 2.0 * lam) * h + w * dh
    d2f = -2.0 * h + 2.0 * (1.0 - 2.0 * lam) * dh + w * d2h
    return f, df, d2f, xx, xy, xz, x_on_ui


@nb.njit(cache=True, inline="always")
def spheroid_contact(rx, ry, rz, uix, uiy, uiz, ujx, ujy, ujz,
                     semi_major_i, semi_minor_i, semi_major_j, semi_minor_j,
                     lam_start, tolerance):
    """Perram–Wertheim contact of two spheroids by safeguarded Newton on ``F'``.

    ``F'(0) = h(0) > 0`` and ``F'(1) = -h(1) < 0``, so ``[0, 1]`` brackets the
    root; the bracket shrinks with the sign of ``F'`` at every iterate. A
    Newton step ``-F'/F''`` that leaves the bracket (or a non-concave
    ``F''``) is replaced by bisection. The iteration stops when the Newton
    step is below ``tolerance`` in ``lam``; the error of ``lam*`` is then about
    that step, the error of ``delta`` second order in it.

    ``lam_start`` warm-starts the solve (the pair's ``lam*`` from the previous
    force evaluation).

    Returns ``(delta, grad_x, grad_y, grad_z, arm_x, arm_y, arm_z, lam,
    iterations)``; ``arm`` is the contact point relative to the centre of
    ``i``; ``lam`` is the value the geometry was computed at (within
    ``tolerance`` of ``lam*``), the next warm start. Coincident centres give ``delta = 0`` with a zero gradient.
    """
    bi2 = semi_minor_i * semi_minor_i
    bj2 = semi_minor_j * semi_minor_j
    ei = semi_major_i * semi_major_i - bi2
    ej = semi_major_j * semi_major_j - bj2
    cos_ij = uix * ujx + uiy * ujy + uiz * ujz
    if rx * rx + ry * ry + rz * rz == 0.0:
        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, lam_start, 0)

    lo = 0.0
    hi = 1.0
    lam = min(max(lam_start, 1e-12), 1.0 - 1e-12)
    iterations = 0
    while True:
        iterations += 1
        f, df, d2f, xx, xy, xz, x_on_ui = _contact_function_derivatives(
            lam, rx, ry, rz, uix, uiy, uiz, ujx, ujy, ujz, bi2, bj2, ei, ej, cos_ij)
        if df > 0.0:
            lo = lam
        else:
            hi = lam
        if d2f < 0.0:
            step = -df / d2f
        else:
            step = np.inf
        if abs(step) <= tolerance or iterations >= MAX_NEWTON_ITERATIONS \
                or hi - lo <= tolerance:
            break
        trial = lam + step
        if not (lo < trial < hi):
            trial = 0.5 * (lo + hi)
        lam = trial

    delta = np.sqrt(max(f, 0.0))
    w = lam * (1.0 - lam)
    if delta > 0.0:
        g = w / delta
    else:
        g = 0.0
    # Contact point: (1 - lam) A_i^-1 x = (1 - lam) (b_i^2 x + e_i (u_i . x) u_i)
    one_minus = 1.0 - lam
    arm_x = one_minus * (bi2 * xx + ei * x_on_ui * uix)
    arm_y = one_minus * (bi2 * xy + ei * x_on_ui * uiy)
    arm_z = one_minus * (bi2 * xz + ei * x_on_ui * uiz)
    return (delta, g * xx, g * xy, g * xz, arm_x, arm_y, arm_z, lam, iterations)
