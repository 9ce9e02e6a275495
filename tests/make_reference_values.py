"""Absolute reference values of the engine's forces, torques, energy and
stress: write them on purpose (docs/determinism.md, "Reference values").

    python tests/make_reference_values.py                      # values again
    python tests/make_reference_values.py --new-configurations # and the starts

Each case of ``CASES`` is one file ``tests/reference/<case>.json``: a fixed
configuration (scene, positions, quaternions, velocities, angular
velocities, Lees–Edwards offset), stored as numbers (shortest round-trip
``repr`` floats, so they load back bit for bit), and what the engine computes
at it: per-particle forces and torques (``System.evaluate_forces``), the
elastic energy and number of contacts (``System.elastic_energy``), and the
measured sums of one sample (``measure.Sampler``: pressure tensor, contact
sums, energies). ``tests/test_reference_values.py`` loads each configuration,
computes the same quantities and compares them within ``RTOL``.

By default the stored configurations are kept and only the values are
computed again; the script prints, per quantity, how far the new values lie
from the old ones (in units of ``RTOL``). A case without a file, or every
case with ``--new-configurations``, gets a new configuration first (seeded:
the same numpy and engine give the same start, but the test never depends
on that, it reads the stored numbers).

The helpers here (``load``, ``compute``, ``compare``) are also what the test
uses, so the test and the script cannot drift apart.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from engine import Scene, System  # noqa: E402
from engine.contact import sphere_contact, spheroid_contact  # noqa: E402
from engine.measure import Sampler  # noqa: E402

DIRECTORY = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference")
COMMAND = "python tests/make_reference_values.py"

#: Relative tolerance of every comparison: ``max |got - ref| <= RTOL * scale``
#: per array, ``scale`` the array's largest magnitude (``SCALES`` for the
#: scalars). Why 1e-12:
#:
#: * rounding alone stays far below it. Each entry is a sum of at most ~15
#:   contact terms, each from some 100-300 floating-point operations (a
#:   Perram–Wertheim solve of a few Newton iterations, well conditioned:
#:   the shape matrices' condition number is alpha^2 <= 4 here). Another
#:   summation order, FMA contraction or not, another CPU or LLVM changes
#:   each term by a few ulps per operation, at most ~1e-13 of the largest
#:   term, and a particle's total by ~15 times that, relative to a scale
#:   that is itself about the largest term: ~1e-14 at worst. Measured:
#:   renumbering the particles (another pair order, every pair solved from
#:   the other side, every sum in another order) moves the values by at most
#:   6e-15 of the scale, most in the dense capped cases
#:   (``test_rounding_alone_stays_within_the_tolerance``, printed by this
#:   script): 1e-12 leaves more than two decades;
#: * a change of the physics does not: k_e or k_d changed by one part in 1e6
#:   moves forces, energy and stress by ~1e-7..1e-6 of the scale, 1e5-1e6
#:   times the tolerance (``test_..._one_part_in_a_million...``).
#:
#: What the values pin besides the physics: the contact solver stops within
#: ``contact_tolerance`` (1e-10) of ``lam*``, from the cold warm start
#: ``d_i / (d_i + d_j)``; a change of the solver's path (warm start, stopping
#: rule) moves spheroid values by up to ~1e-9 and fails the test on purpose:
#: regenerate then, after checking the physics tests (tests/test_forces.py).
RTOL = 1e-12

#: Arrays compared (per-particle or tensor), and scalars with the scale
#: their rounding error is relative to: a sum of signed terms (``vTR``, the
#: tensor's off-diagonal entries) can cancel, so its scale is a bound of the
#: sum of the terms' magnitudes (Cauchy–Schwarz: sum |v.vR| <= sqrt(vT2 vR2)).
ARRAYS = ("force", "torque", "pressure_tensor")
SCALARS = ("elastic_energy", "sample_elastic_energy", "kinetic_energy", "vT2", "vR2",
           "vTR", "power_dissipated")
INTEGERS = ("contacts", "sample_contacts")

#: Shared by every generated configuration.
GAMMADOT = 0.01
DENSE_PHI = 0.66
PAIRS_PHI = 0.02
CAP = 0.1

#: name -> (N, alpha, phi, mu, kind, seed). ``pairs``: hand-placed pairs in a
#: dilute box (eight slots, one pair each: pairs 0-3 across the sheared ``y``
#: boundary, 0, 1, 4 and 5 across the ``x`` boundary; pairs ``ALIGNED_PAIRS``
#: with parallel axes, for which the contact has a closed form that the test
#: checks; pair ``APART_PAIR`` just apart, ``delta = 1.03``).
#: ``dense``: a random packing from ``System.create``, sheared at
#: ``GAMMADOT`` to a strain of 0.3 (Lees–Edwards offset 0.3 L), then random
#: velocities and angular velocities added so that dissipation matters.
#: ``alpha = 2`` is slender (the case names say "screened" from when its
#: force pass screened its pairs first); ``mu``
#: finite is capped.
CASES = {
    "spheres_pairs": (16, 1.0, PAIRS_PHI, math.inf, "pairs", 11),
    "spheres_dense": (48, 1.0, DENSE_PHI, math.inf, "dense", 12),
    "spheres_dense_capped": (48, 1.0, DENSE_PHI, CAP, "dense", 13),
    "alpha1.02_pairs": (16, 1.02, PAIRS_PHI, math.inf, "pairs", 21),
    "alpha1.02_dense": (48, 1.02, DENSE_PHI, math.inf, "dense", 22),
    "alpha1.02_dense_capped": (48, 1.02, DENSE_PHI, CAP, "dense", 23),
    "alpha2_pairs_screened": (16, 2.0, PAIRS_PHI, math.inf, "pairs", 31),
    "alpha2_dense_screened": (96, 2.0, DENSE_PHI, math.inf, "dense", 32),
    "alpha2_dense_screened_capped": (96, 2.0, DENSE_PHI, CAP, "dense", 33),
}

#: Pairs cases: the pairs with parallel axes (closed-form contact).
ALIGNED_PAIRS = (0, 1, 4, 6)
APART_PAIR = 7
STATE_ARRAYS = ("pos", "vel", "omega", "quat")


# -- configurations ------------------------------------------------------------

def _random_unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _quaternion_of_axis(u):
    """A unit quaternion turning ``e_1`` onto the unit vector ``u``."""
    e = np.array([1.0, 0.0, 0.0])
    c = float(e @ u)
    v = np.cross(e, u)
    q = np.array([1.0 + c, v[0], v[1], v[2]])
    return q / np.linalg.norm(q)


def _pairs_state(scene, rng):
    """Eight pairs, one per slot of a 2x2x2 grid; the slots of the lower
    layer sit on the ``y`` boundary, two on the ``x`` boundary too."""
    n, length = scene.N, scene.box_length
    pos = np.zeros((n, 3))
    quat = np.zeros((n, 4))
    diameter = np.where(np.arange(n) % 2 == 0, 1.0, 1.4)
    a, b = scene.semi_axes(diameter)
    targets = rng.uniform(0.85, 0.99, size=8)
    targets[APART_PAIR] = 1.03
    # slot centres half a box apart in x or z, or in y; x = 0 and y = 0 on
    # the boundaries (every pair of the lower layer crosses the y boundary)
    slots = [(x, y, z) for y in (0.0, 0.5) for x in (0.0, 0.5) for z in (0.25, 0.75)]
    for p, slot in enumerate(slots):
        i, j = 2 * p, 2 * p + 1
        ui = _random_unit(rng)
        uj = ui if p in ALIGNED_PAIRS else _random_unit(rng)
        direction = _random_unit(rng)
        if scene.is_sphere:
            unit = 1.0 / (a[i] + a[j])
        else:
            unit = spheroid_contact(tuple(direction), tuple(ui), tuple(uj), (a[i], b[i]),
                                    (a[j], b[j]), 0.5, 1e-14)[0]
        r = direction * targets[p] / unit
        centre = np.array(slot) * length
        pos[i] = centre - 0.5 * r
        pos[j] = centre + 0.5 * r
        quat[i] = _quaternion_of_axis(ui)
        quat[j] = quat[i] if p in ALIGNED_PAIRS else _quaternion_of_axis(uj)
    vel = rng.normal(scale=0.05, size=(n, 3))
    vel[:, 0] += scene.gammadot * pos[:, 1]
    omega = rng.normal(scale=0.05, size=(n, 3))
    # unwrapped positions; System wraps them with the Lees–Edwards rule
    return {"pos": pos, "vel": vel, "omega": omega, "quat": quat,
            "offset": 0.3137 * length}


def _dense_state(scene, rng):
    system = System.create(scene)
    system.advance_strain(0.3)
    vel = system.vel + rng.normal(scale=0.02, size=(scene.N, 3))
    omega = system.omega + rng.normal(scale=0.02, size=(scene.N, 3))
    return {"pos": system.pos, "vel": vel, "omega": omega, "quat": system.quat,
            "offset": system.offset}


def new_configuration(name):
    """A fresh case ``{"scene": ..., "state": ...}``, its positions wrapped
    into the box as ``System`` leaves them (so loading it changes nothing)."""
    n, alpha, phi, mu, kind, seed = CASES[name]
    scene = Scene(N=n, alpha=alpha, phi=phi, gammadot=GAMMADOT, mu=mu, seed=seed)
    rng = np.random.default_rng(seed)
    state = (_pairs_state if kind == "pairs" else _dense_state)(scene, rng)
    if scene.is_sphere:
        state["quat"] = np.zeros((0, 4))
    system = System(scene, state)
    return {"case": name, "kind": kind, "scene": scene.as_dict(),
            "state": {"offset": system.offset,
                      **{k: np.array(getattr(system, k)) for k in STATE_ARRAYS}}}


# -- what the engine computes ----------------------------------------------------

def scene_of(case, **changes):
    fields = dict(case["scene"])
    fields["mu"] = float(fields["mu"])
    return Scene(**fields).replace(**changes)


def system_of(case, **changes):
    """The stored configuration in a ``System`` (scene fields ``changes``d)."""
    state = case["state"]
    return System(scene_of(case, **changes), {
        "offset": state["offset"],
        **{k: np.array(state[k], dtype=np.float64).reshape(-1, 4 if k == "quat" else 3)
           for k in STATE_ARRAYS}})


def compute(case, order=None, **changes):
    """The reference quantities at the stored configuration, through the
    engine's own entry points: ``System`` builds the neighbour list and
    evaluates the forces as a step does (``integrate.evaluate_forces``, the
    scene's variant), ``System.elastic_energy``, and one ``Sampler`` sample
    (every group). ``changes`` alter scene fields (``k_e=...``); ``order``
    numbers the particles anew (``order[new] = old``, keeping parity, hence
    sizes) and returns the results in the stored numbering."""
    if order is not None:
        case = _renumbered(case, order)
    system = system_of(case, **changes)
    energy, contacts = system.elastic_energy()
    sample = Sampler(system.scene).sample(system)
    n = system.scene.N
    out = {"force": system.force.copy(), "torque": system.torque.copy(),
           "elastic_energy": float(energy), "contacts": int(contacts),
           "pressure_tensor": np.array(sample["pressure_tensor"]),
           "sample_contacts": int(sample["contacts"]),
           "sample_elastic_energy": float(sample["elastic_energy"]) * n,
           "kinetic_energy": float(sample["kinetic_energy"]) * n,
           **{k: float(sample[k]) for k in ("vT2", "vR2", "vTR", "power_dissipated")}}
    if order is not None:
        back = np.argsort(order)
        out["force"] = out["force"][back]
        out["torque"] = out["torque"][back]
    return out


def _renumbered(case, order):
    state = dict(case["state"])
    for k in STATE_ARRAYS:
        arr = np.asarray(state[k], dtype=np.float64)
        state[k] = arr[order] if arr.shape[0] else arr
    return {**case, "state": state}


def reversed_order(n):
    """``order[new] = old``: both species numbered backwards (parity kept)."""
    order = np.empty(n, dtype=np.int64)
    order[0::2] = np.arange(n - 2, -1, -2)
    order[1::2] = np.arange(n - 1, 0, -2)
    return order


def scale(values, name):
    """What the rounding error of ``values[name]`` is relative to."""
    if name in ARRAYS:
        return float(np.max(np.abs(values[name])))
    if name == "vTR":
        return math.sqrt(values["vT2"] * values["vR2"])
    return abs(values[name])


def deviations(got, reference):
    """``{quantity: max |got - reference| / scale}`` (scale of the reference;
    integers: the absolute difference)."""
    out = {}
    for name in ARRAYS + SCALARS:
        s = scale(reference, name)
        diff = float(np.max(np.abs(np.asarray(got[name]) - np.asarray(reference[name]))))
        out[name] = diff / s if s > 0.0 else (0.0 if diff == 0.0 else math.inf)
    for name in INTEGERS:
        out[name] = float(abs(got[name] - reference[name]))
    return out


def compare(got, reference, rtol=RTOL):
    """The quantities outside the tolerance, as lines (empty: all agree)."""
    return [f"{name}: deviation {value:.3g} of its scale (tolerance {rtol:g})"
            if name not in INTEGERS else f"{name}: {got[name]} against {reference[name]}"
            for name, value in deviations(got, reference).items()
            if (value > rtol if name not in INTEGERS else value != 0.0)]


# -- margins: nothing of the stored state may sit at a threshold ----------------

def margins(case):
    """The smallest ``|1 - delta|`` of the listed pairs and, for capped
    scenes, the smallest ``| |F_t| / (mu |F_el|) - 1 |`` of the contacts:
    rounding must not be able to flip a contact or the cap."""
    system = system_of(case)
    scene, p = system.scene, system.particles
    axis = system.axis
    length, offset = scene.box_length, system.offset
    edge, cap = math.inf, math.inf
    for i, j in zip(system._first, system.partner):
        r = system.pos[j] - system.pos[i]
        image = math.floor(r[1] / length + 0.5)
        r[1] -= image * length
        r[0] -= image * offset
        r[0] -= length * math.floor(r[0] / length + 0.5)
        r[2] -= length * math.floor(r[2] / length + 0.5)
        if scene.is_sphere:
            g = sphere_contact(tuple(r), p.semi_major[i], p.semi_major[j])
        else:
            g = spheroid_contact(tuple(r), tuple(axis[i]), tuple(axis[j]),
                                 (p.semi_major[i], p.semi_minor[i]),
                                 (p.semi_major[j], p.semi_minor[j]), 0.5, 1e-14)
        delta, grad, arm = g[0], np.array(g[1:4]), np.array(g[4:7])
        edge = min(edge, abs(1.0 - delta))
        if delta < 1.0 and scene.capped:
            vc = (system.vel[i] - system.vel[j] + np.array([image * scene.gammadot * length,
                                                            0, 0])
                  + np.cross(system.omega[i], arm) - np.cross(system.omega[j], arm - r))
            normal = grad / np.linalg.norm(grad)
            dis = -scene.k_d * vc
            tangential = np.linalg.norm(dis - (dis @ normal) * normal)
            limit = scene.mu * scene.k_e * (1.0 - delta) * np.linalg.norm(grad)
            cap = min(cap, abs(tangential / limit - 1.0))
    return edge, cap


# -- the files -----------------------------------------------------------------------

def path_of(name):
    return os.path.join(DIRECTORY, f"{name}.json")


def load(name):
    with open(path_of(name)) as f:
        case = json.load(f)
    for key in ARRAYS:
        case["expected"][key] = np.array(case["expected"][key], dtype=np.float64)
    return case


def _number(x):
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    x = float(x)
    if math.isinf(x):
        return '"inf"' if x > 0 else '"-inf"'
    return repr(x)


def _dumps(obj, indent=0):
    """JSON with one row of an array per line; floats as shortest
    round-trip ``repr``."""
    pad = "  " * indent
    if isinstance(obj, dict):
        items = [f'{pad}  {json.dumps(k)}: {_dumps(v, indent + 1).lstrip()}'
                 for k, v in obj.items()]
        return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()
    if isinstance(obj, (list, tuple)):
        if obj and isinstance(obj[0], (list, tuple)):
            rows = [pad + "  [" + ", ".join(_number(x) for x in row) + "]" for row in obj]
            return pad + "[\n" + ",\n".join(rows) + "\n" + pad + "]"
        return pad + "[" + ", ".join(_number(x) for x in obj) + "]"
    if isinstance(obj, str):
        return pad + json.dumps(obj)
    return pad + _number(obj)


def write(case):
    os.makedirs(DIRECTORY, exist_ok=True)
    expected = case["expected"]
    body = {
        "case": case["case"], "kind": case["kind"],
        "about": "Reference values of the engine (tests/test_reference_values.py); "
                 f"written by {COMMAND}: the configuration, then what the engine "
                 "computes at it. Lab frame, units of docs/model.md.",
        "scene": case["scene"],
        "state": case["state"],
        "expected": {k: expected[k] for k in ARRAYS + SCALARS + INTEGERS},
        "margins": case["margins"],
    }
    with open(path_of(case["case"]), "w") as f:
        f.write(_dumps(body) + "\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--new-configurations", action="store_true",
                        help="generate every configuration anew (else keep the stored ones)")
    parser.add_argument("cases", nargs="*", help=f"cases (default all: {', '.join(CASES)})")
    args = parser.parse_args(argv)
    for name in args.cases or CASES:
        old = load(name) if os.path.exists(path_of(name)) else None
        case = new_configuration(name) if args.new_configurations or old is None else old
        reloaded = system_of(case)
        for k in STATE_ARRAYS:  # a stored configuration loads unchanged
            assert np.array_equal(getattr(reloaded, k),
                                  np.asarray(case["state"][k]).reshape(
                                      getattr(reloaded, k).shape)), (name, k)
        case["expected"] = compute(case)
        edge, cap = margins(case)
        case["margins"] = {"min_abs_1_minus_delta": edge, "min_abs_cap_ratio_minus_1": cap}
        rounding = max(deviations(compute(case, order=reversed_order(case["scene"]["N"])),
                                  case["expected"]).values())
        e = case["expected"]
        print(f"{name}: {e['contacts']} contacts, |F| max {np.abs(e['force']).max():.3g}, "
              f"margins {edge:.2g} (edge) {cap:.2g} (cap); renumbered: {rounding:.2g}")
        if edge < 1e-6 or cap < 1e-6:
            raise SystemExit(f"{name}: a pair sits within 1e-6 of a threshold; "
                             "change its seed in CASES")
        if old is not None:
            if case is not old:
                print("  new configuration")
            else:
                for q, d in deviations(case["expected"], old["expected"]).items():
                    if d != 0.0:
                        print(f"  {q}: changed by {d:.3g} of its scale "
                              f"({d / RTOL:.3g} x RTOL)")
        write(case)


if __name__ == "__main__":
    main()
