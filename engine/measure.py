"""Instantaneous measurements of a state (docs/model.md, section 5).

A sample is a handful of sums over particles and over contacts of one state;
``engine.run`` takes a sample at fixed intervals of strain, keeps the time
series, and turns their time averages into the summary values (see
``summarise``). The contact geometry is recomputed at sample time with the
engine's own pair functions (``engine.forces.pair_contact``,
``contact_velocity``, ``cap_tangential``) on a *copy* of the warm-start
``lam`` of the pairs, so that measuring never changes the trajectory.

Groups (a run measures any subset; what is not asked for is not computed: the
kernels take the groups as numba literal flags, so each compiled and cached
variant contains only the parts asked for, and a kernel no group needs is not
called):

``stress``
    Pressure tensor (``v' = v - gammadot y x_hat`` the non-affine velocity,
    ``V = L^3``, ``F_ij = F_el + F_dis`` the force on ``i`` from ``j``, with the
    cap when ``mu`` is finite)::

        P_ab = (1/V) [ sum_i m_i v'_ia v'_ib + sum_pairs (r_i - r_j)_a F_ij,b ]

    ``p = tr P / 3``, ``sigma = -P_xy``, ``eta = sigma / gammadot``,
    ``power_in = sigma gammadot V``. (For spheroids ``P`` is not symmetric at
    one instant; its antisymmetric part is the total torque, zero on time
    average in steady state.)
``velocity``
    Sums over particles of ``|v'|^2``, ``|w|^2`` and ``w_z`` (lab frame), and
    for spheroids of the squared body-frame components of ``w~ = R^T w``.
``contacts``
    Over contacts (``delta < 1``), with ``v_ij = v_i - v_j`` (image shift
    included) and ``vR_ij = w_i x (r_C - r_i) - w_j x (r_C - r_j)``: the
    number of contacts and the sums of ``|v_ij|^2``, ``v_ij . vR_ij``,
    ``|vR_ij|^2`` and of the dissipated power ``-F_dis . vC``
    (``= k_d |vC|^2`` when uncapped).
``energy``
    Elastic energy ``sum k_e (1 - delta)^2 / 2`` and kinetic energy
    (non-affine translational plus rotational), both per particle.

Why these sums: every summary value of docs/model.md, section 5 is a smooth function of the
time averages of them (ratios of averaged rms values, fractions of averaged
contact sums), which ``timeseries.errors`` turns into a value and an error.

The kernels are deterministic and independent of the thread count: pair terms
are accumulated per first particle in a fixed order, then summed serially.

Tests: ``tests/test_measure.py``.
"""
import math

import numba as nb
import numpy as np
from numba import literally

from . import specialise
from .forces import contact_velocity, dissipative_force, pair_contact
from .jit import kernel
from .rotation import rotate_to_body
from .system import params_of, variant_of

#: Measurement groups in canonical order.
GROUPS = ("stress", "velocity", "contacts", "energy")

# Columns of the per-sample pair sums.
P_VIRIAL = 0          # 9 columns: sum (r_i - r_j)_a F_b, index 3 a + b
P_CONTACTS = 9
P_VT2 = 10            # sum |v_ij|^2
P_VTR = 11            # sum v_ij . vR_ij
P_VR2 = 12            # sum |vR_ij|^2
P_DISSIPATION = 13    # sum -F_dis . vC
P_ELASTIC = 14        # sum k_e (1 - delta)^2 / 2
PAIR_COLUMNS = 15

# Columns of the per-sample particle sums.
Q_KINETIC = 0         # 9 columns: sum m v'_a v'_b
Q_V2 = 9              # sum |v'|^2
Q_W2 = 10             # sum |w|^2
Q_WZ = 11             # sum w_z
Q_WBODY = 12          # 3 columns: sum w~_k^2
Q_KINETIC_ENERGY = 15
PARTICLE_COLUMNS = 16


@kernel(noinline=True, error_model="numpy")
def _pair_row(i, pairs, config, bodies, params, rows, spheroid, capped, stress, contacts,
              energy):
    """Row ``i`` of ``pair_rows``: the sums over the listed pairs of first
    member ``i``, into ``rows[i]``."""
    row_start, first, partner, pair_lam = pairs.row_start, pairs.first, pairs.partner, pairs.lam
    pos, vel, omega, axis, offset = (config.pos, config.vel, config.omega, config.axis,
                                     config.offset)
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    k_e = params.k_e
    shear_velocity = params.gammadot * params.box_length
    for c in range(PAIR_COLUMNS):
        rows[i, c] = 0.0
    for k in range(row_start[i], row_start[i + 1]):
        geometry = pair_contact(k, first, partner, pos, axis, semi_major, semi_minor,
                                pair_lam, params, offset, spheroid)
        (delta, gx, gy, gz, ax, ay, az, rx, ry, rz, image_y, _) = geometry
        if delta >= 1.0:
            continue
        j = partner[k]
        if energy:
            rows[i, P_ELASTIC] += 0.5 * k_e * (1.0 - delta) ** 2
        if stress or contacts:
            tx, ty, tz, qx, qy, qz = contact_velocity(i, j, geometry, vel, omega,
                                                      shear_velocity)
            elastic = -k_e * (1.0 - delta)
            dx, dy, dz = dissipative_force((tx + qx, ty + qy, tz + qz), (gx, gy, gz),
                                           elastic, params, capped)
            if stress:
                fx = elastic * gx + dx
                fy = elastic * gy + dy
                fz = elastic * gz + dz
                # (r_i - r_j) = -r
                rows[i, P_VIRIAL + 0] -= rx * fx
                rows[i, P_VIRIAL + 1] -= rx * fy
                rows[i, P_VIRIAL + 2] -= rx * fz
                rows[i, P_VIRIAL + 3] -= ry * fx
                rows[i, P_VIRIAL + 4] -= ry * fy
                rows[i, P_VIRIAL + 5] -= ry * fz
                rows[i, P_VIRIAL + 6] -= rz * fx
                rows[i, P_VIRIAL + 7] -= rz * fy
                rows[i, P_VIRIAL + 8] -= rz * fz
            if contacts:
                rows[i, P_CONTACTS] += 1.0
                rows[i, P_VT2] += tx * tx + ty * ty + tz * tz
                rows[i, P_VTR] += tx * qx + ty * qy + tz * qz
                rows[i, P_VR2] += qx * qx + qy * qy + qz * qz
                rows[i, P_DISSIPATION] -= (dx * (tx + qx) + dy * (ty + qy)
                                           + dz * (tz + qz))


@kernel(parallel=True)
def pair_rows(pairs, config, bodies, params, rows, spheroid, capped, stress, contacts,
              energy):
    """Per first particle ``i``, the sums over its listed pairs (columns
    ``P_*`` of ``rows``, shape ``(N, PAIR_COLUMNS)``) in ``config``
    (``engine.records``); ``pairs.lam`` is updated (pass a copy).

    The flags are numba literals (call through ``engine.specialise.call``):
    one compiled variant per combination, unused branches removed.

    The parallel loop only calls ``_pair_row``: numba types the body of a
    parallel loop twice, and compiles it into three libraries of its own, so
    a small body keeps the compilation short; the index goes as a ``uint64``
    so that ``_pair_row`` is compiled once (``engine.jit``)."""
    spheroid, capped = literally(spheroid), literally(capped)
    stress, contacts, energy = literally(stress), literally(contacts), literally(energy)
    for task in nb.prange(pairs.row_start.shape[0] - 1):
        _pair_row(np.uint64(task), pairs, config, bodies, params, rows, spheroid, capped,
                  stress, contacts, energy)



@kernel(parallel=True)
def particle_rows(config, bodies, gammadot, rows, spheroid, stress, velocity, energy):
    """Per particle of ``config``, the terms of the particle sums (columns
    ``Q_*`` of ``rows``, shape ``(N, PARTICLE_COLUMNS)``); flags as in
    ``pair_rows``."""
    pos, vel, omega, quat = config.pos, config.vel, config.omega, config.quat
    mass, inertia_axial, inertia_transverse = (bodies.mass, bodies.inertia_axial,
                                               bodies.inertia_transverse)
    spheroid, stress = literally(spheroid), literally(stress)
    velocity, energy = literally(velocity), literally(energy)
    for i in nb.prange(pos.shape[0]):
        for c in range(PARTICLE_COLUMNS):
            rows[i, c] = 0.0
        vx = vel[i, 0] - gammadot * pos[i, 1]
        vy = vel[i, 1]
        vz = vel[i, 2]
        m = mass[i]
        if stress:
            rows[i, Q_KINETIC + 0] = m * vx * vx
            rows[i, Q_KINETIC + 1] = m * vx * vy
            rows[i, Q_KINETIC + 2] = m * vx * vz
            rows[i, Q_KINETIC + 3] = m * vy * vx
            rows[i, Q_KINETIC + 4] = m * vy * vy
            rows[i, Q_KINETIC + 5] = m * vy * vz
            rows[i, Q_KINETIC + 6] = m * vz * vx
            rows[i, Q_KINETIC + 7] = m * vz * vy
            rows[i, Q_KINETIC + 8] = m * vz * vz
        wx = omega[i, 0]
        wy = omega[i, 1]
        wz = omega[i, 2]
        v2 = vx * vx + vy * vy + vz * vz
        w2 = wx * wx + wy * wy + wz * wz
        if velocity:
            rows[i, Q_V2] = v2
            rows[i, Q_W2] = w2
            rows[i, Q_WZ] = wz
        if spheroid:
            if velocity or energy:
                b1, b2, b3 = rotate_to_body(quat[i], wx, wy, wz)
                if velocity:
                    rows[i, Q_WBODY + 0] = b1 * b1
                    rows[i, Q_WBODY + 1] = b2 * b2
                    rows[i, Q_WBODY + 2] = b3 * b3
                if energy:
                    rows[i, Q_KINETIC_ENERGY] = 0.5 * (
                        m * v2 + inertia_axial[i] * b1 * b1
                        + inertia_transverse[i] * (b2 * b2 + b3 * b3))
        elif energy:
            rows[i, Q_KINETIC_ENERGY] = 0.5 * (m * v2 + inertia_axial[i] * w2)



@kernel
def _column_sums(rows, out):
    """Serial sums over rows (a fixed order: thread-count independent)."""
    for c in range(rows.shape[1]):
        out[c] = 0.0
    for i in range(rows.shape[0]):
        for c in range(rows.shape[1]):
            out[c] += rows[i, c]


class Sampler:
    """Takes samples of a ``System`` for a set of measurement groups.

    ``sample(system)`` returns a dict of the per-sample series values (see
    ``SERIES``), only for the groups measured.
    """

    def __init__(self, scene, groups=GROUPS):
        groups = normalise_groups(groups)
        self.scene = scene
        self.groups = groups
        self.stress = "stress" in groups
        self.velocity = "velocity" in groups
        self.contacts = "contacts" in groups
        self.energy = "energy" in groups
        self.volume = scene.box_length ** 3
        # This sampler's scene decides the evaluator and the constants.
        self._variant = variant_of(scene)
        self._params = params_of(scene)
        n = scene.N
        self._pair_rows = np.zeros((n, PAIR_COLUMNS))
        self._particle_rows = np.zeros((n, PARTICLE_COLUMNS))
        self._pair_sums = np.zeros(PAIR_COLUMNS)
        self._particle_sums = np.zeros(PARTICLE_COLUMNS)
        self._axis = np.zeros((n, 3))

    def raw_sums(self, system):
        """``(pair_sums, particle_sums)`` of the current state (columns
        ``P_*`` and ``Q_*``; those of unmeasured groups are zero)."""
        variant = self._variant
        config = system._configuration()._replace(axis=self._axis)
        self._pair_sums[:] = 0.0
        self._particle_sums[:] = 0.0
        if self.stress or self.contacts or self.energy:
            if variant.spheroid:
                from .integrate import symmetry_axes
                symmetry_axes(system.quat, self._axis)
            specialise.call(
                pair_rows, system._pairs(system.pair_lam.copy()), config, system._bodies,
                self._params, self._pair_rows, variant.spheroid, variant.capped,
                self.stress, self.contacts, self.energy)
            _column_sums(self._pair_rows, self._pair_sums)
        if self.stress or self.velocity or self.energy:
            specialise.call(
                particle_rows, config, system._bodies, self.scene.gammadot,
                self._particle_rows, variant.spheroid, self.stress, self.velocity,
                self.energy)
            _column_sums(self._particle_rows, self._particle_sums)
        return self._pair_sums.copy(), self._particle_sums.copy()

    def sample(self, system):
        pair, particle = self.raw_sums(system)
        n = self.scene.N
        out = {}
        if self.stress:
            tensor = ((particle[Q_KINETIC:Q_KINETIC + 9] + pair[P_VIRIAL:P_VIRIAL + 9])
                      / self.volume).reshape(3, 3)
            out["pressure_tensor"] = tensor
            out["p"] = np.trace(tensor) / 3.0
            out["sigma"] = -tensor[0, 1]
            out["power_in"] = -tensor[0, 1] * self.scene.gammadot * self.volume
        if self.velocity:
            out["v2"] = particle[Q_V2] / n
            out["w2"] = particle[Q_W2] / n
            out["wz"] = particle[Q_WZ] / n
            if self._variant.spheroid:
                out["wbody2"] = particle[Q_WBODY:Q_WBODY + 3] / n
        if self.contacts:
            out["contacts"] = pair[P_CONTACTS]
            out["vT2"] = pair[P_VT2]
            out["vTR"] = pair[P_VTR]
            out["vR2"] = pair[P_VR2]
            out["power_dissipated"] = pair[P_DISSIPATION]
        if self.energy:
            out["elastic_energy"] = pair[P_ELASTIC] / n
            out["kinetic_energy"] = particle[Q_KINETIC_ENERGY] / n
        return out


def normalise_groups(groups):
    """Groups as a tuple in canonical order; ``"all"`` means every group.
    Raises ``ValueError`` naming an unknown group."""
    if isinstance(groups, str):
        groups = [g.strip() for g in groups.split(",") if g.strip()]
    groups = list(groups)
    if "all" in groups:
        return GROUPS
    for g in groups:
        if g not in GROUPS:
            raise ValueError(f"unknown measurement group {g!r}: choose from "
                             f"{', '.join(GROUPS)} or all")
    if not groups:
        raise ValueError(f"no measurement group given: choose from {', '.join(GROUPS)}")
    return tuple(g for g in GROUPS if g in groups)


#: Per-sample series: name -> (group, shape suffix, units, long_name, sphere?).
#: ``sphere`` False means the series exists for spheroids only.
SERIES = {
    "pressure_tensor": ("stress", (3, 3), "k_e d_s^-3",
                        "pressure tensor P_ab = (1/V)[sum_i m v'_a v'_b + sum_pairs "
                        "(r_i - r_j)_a F_ij,b]", True),
    "p": ("stress", (), "k_e d_s^-3", "pressure tr(P)/3", True),
    "sigma": ("stress", (), "k_e d_s^-3", "shear stress -P_xy", True),
    "power_in": ("stress", (), "k_e t0^-1", "power input sigma gammadot V", True),
    "v2": ("velocity", (), "d_s^2 t0^-2",
           "mean over particles of |v_i - gammadot y_i x|^2", True),
    "w2": ("velocity", (), "t0^-2", "mean over particles of |w_i|^2 (lab frame)", True),
    "wz": ("velocity", (), "t0^-1", "mean over particles of w_z (lab frame)", True),
    "wbody2": ("velocity", (3,), "t0^-2",
               "mean over particles of the squared body-frame angular velocity "
               "components (R^T w)_k^2, k = 1 the symmetry axis", False),
    "contacts": ("contacts", (), "1", "number of contacts (delta < 1)", True),
    "vT2": ("contacts", (), "d_s^2 t0^-2", "sum over contacts of |v_ij|^2", True),
    "vTR": ("contacts", (), "d_s^2 t0^-2", "sum over contacts of v_ij . vR_ij", True),
    "vR2": ("contacts", (), "d_s^2 t0^-2", "sum over contacts of |vR_ij|^2", True),
    "power_dissipated": ("contacts", (), "k_e t0^-1",
                         "dissipated power sum over contacts of -F_dis . vC", True),
    "elastic_energy": ("energy", (), "k_e",
                       "elastic energy per particle sum k_e (1 - delta)^2 / 2 / N", True),
    "kinetic_energy": ("energy", (), "k_e",
                       "kinetic energy per particle (non-affine translational plus "
                       "rotational)", True),
}


def series_names(scene, groups):
    """Names of the series a run of ``scene`` measuring ``groups`` records."""
    groups = normalise_groups(groups)
    return [name for name, (group, _, _, _, sphere) in SERIES.items()
            if group in groups and (sphere or not scene.is_sphere)]


def _sqrt(x):
    return np.sqrt(x) if x >= 0.0 else np.float64(np.nan)


#: Summary values: name -> (group(s) needed, units, long_name).
SUMMARY = {
    "p": (("stress",), "k_e d_s^-3", "pressure tr(P)/3, time average"),
    "sigma": (("stress",), "k_e d_s^-3", "shear stress -P_xy, time average"),
    "eta": (("stress",), "k_e t0 d_s^-3", "shear viscosity sigma / gammadot"),
    "power_in": (("stress",), "k_e t0^-1", "power input sigma gammadot V, time average"),
    "v": (("velocity",), "d_s t0^-1", "rms non-affine velocity sqrt(<|v - gammadot y x|^2>)"),
    "w": (("velocity",), "t0^-1", "rms angular velocity sqrt(<|w|^2>) (lab frame)"),
    "v_over_w": (("velocity",), "d_s", "ratio v / w of the averaged rms values"),
    "W": (("velocity",), "1",
          "(w~2_rms + w~3_rms) / (2 w~1_rms), body-frame rms angular velocities "
          "(ellipsoids only; NaN for spheres)"),
    "wz_over_gammadot": (("velocity",), "1", "mean lab-frame <w_z> / gammadot"),
    "frac_T": (("contacts",), "1", "T / (T + X + R), T = <|v_ij|^2> over contacts"),
    "frac_X": (("contacts",), "1", "X / (T + X + R), X = 2 <v_ij . vR_ij> over contacts"),
    "frac_R": (("contacts",), "1", "R / (T + X + R), R = <|vR_ij|^2> over contacts"),
    "gRT": (("contacts",), "1",
            "<v_ij . vR_ij> / (sqrt(<|v_ij|^2>) sqrt(<|vR_ij|^2>)) over contacts"),
    "vC_over_gammadot": (("contacts",), "d_s",
                         "rms contact velocity difference sqrt(<|vC|^2>) / gammadot"),
    "z": (("contacts",), "1", "contacts per particle 2 N_contacts / N"),
    "power_dissipated": (("contacts",), "k_e t0^-1",
                         "dissipated power sum over contacts -F_dis . vC "
                         "(= k_d |vC|^2 uncapped), time average"),
    "power_balance": (("stress", "contacts"), "k_e t0^-1",
                      "power_in - power_dissipated, time average (zero in steady "
                      "state); its error accounts for their correlation"),
    "elastic_energy": (("energy",), "k_e", "elastic energy per particle, time average"),
    "kinetic_energy": (("energy",), "k_e",
                       "kinetic energy per particle (non-affine translational plus "
                       "rotational), time average"),
}


def summary_names(groups):
    groups = normalise_groups(groups)
    return [name for name, (needs, _, _) in SUMMARY.items()
            if all(g in groups for g in needs)]


def summarise(series, scene, groups):
    """Summary values with errors from the time series (``timeseries.errors``).

    ``series`` maps series names to arrays with the sample index first.
    Returns ``{name: (value, error, block_size, reliable)}``. Every value is a
    function of time averages of the series (ratios of the averaged rms values,
    fractions of the averaged contact sums); its error is the jackknife over
    blocks of that function, which includes the correlations between series.
    """
    from timeseries.errors import estimate

    gammadot = scene.gammadot
    n = scene.N
    groups = normalise_groups(groups)
    out = {}

    def put(name, function, arrays):
        out[name] = estimate(function, [np.asarray(a, dtype=np.float64) for a in arrays])

    if "stress" in groups:
        put("p", lambda a: a, [series["p"]])
        put("sigma", lambda a: a, [series["sigma"]])
        put("eta", lambda a: a / gammadot, [series["sigma"]])
        put("power_in", lambda a: a, [series["power_in"]])
    if "velocity" in groups:
        put("v", _sqrt, [series["v2"]])
        put("w", _sqrt, [series["w2"]])
        put("v_over_w", lambda a, b: _sqrt(a) / _sqrt(b), [series["v2"], series["w2"]])
        if scene.is_sphere:
            out["W"] = (math.nan, math.nan, 1, False)
        else:
            wb = np.asarray(series["wbody2"])
            put("W", lambda a, b, c: (_sqrt(b) + _sqrt(c)) / (2.0 * _sqrt(a)),
                [wb[:, 0], wb[:, 1], wb[:, 2]])
        put("wz_over_gammadot", lambda a: a / gammadot, [series["wz"]])
    if "contacts" in groups:
        parts = [series["vT2"], series["vTR"], series["vR2"]]
        put("frac_T", lambda t, x, r: t / (t + 2.0 * x + r), parts)
        put("frac_X", lambda t, x, r: 2.0 * x / (t + 2.0 * x + r), parts)
        put("frac_R", lambda t, x, r: r / (t + 2.0 * x + r), parts)
        put("gRT", lambda t, x, r: x / (_sqrt(t) * _sqrt(r)), parts)
        put("vC_over_gammadot", lambda t, x, r, c: _sqrt((t + 2.0 * x + r) / c) / gammadot,
            parts + [series["contacts"]])
        put("z", lambda c: 2.0 * c / n, [series["contacts"]])
        put("power_dissipated", lambda a: a, [series["power_dissipated"]])
    if "stress" in groups and "contacts" in groups:
        put("power_balance", lambda a, b: a - b,
            [series["power_in"], series["power_dissipated"]])
    if "energy" in groups:
        put("elastic_energy", lambda a: a, [series["elastic_energy"]])
        put("kinetic_energy", lambda a: a, [series["kinetic_energy"]])
    return out
