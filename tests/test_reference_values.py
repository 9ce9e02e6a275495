"""Absolute reference values: the engine's forces, torques, elastic energy,
contacts and stress at fixed configurations, against numbers committed in
tests/reference/*.json (docs/determinism.md, "Reference values").

Every other bit-for-bit test is relative (a split run against a continuous
one, one process against another); a physics change that stays
self-consistent passes them all. These do not: a stiffness ``k_e`` or a
dissipation ``k_d`` changed by one part in a million fails them (tested
below, with the same comparison), and rounding alone (another summation
order) passes them (tested below too). The tolerance and its reasons:
``make_reference_values.RTOL``.

The configurations (spheres, ``alpha = 1.02``, ``alpha = 2``, each
uncapped and capped, hand-placed pairs and sheared dense packings, with
velocities, angular velocities and a Lees–Edwards offset) are stored as
numbers; nothing is drawn at random here. If the physics or the numerics
changed on purpose, regenerate the values with
``python tests/make_reference_values.py`` and commit the files.
"""
import math

import numpy as np
import pytest

import make_reference_values as ref

NAMES = list(ref.CASES)
REGENERATE = (f"if the physics changed on purpose, regenerate with {ref.COMMAND} "
              "(and say why in CHANGELOG.md)")


@pytest.fixture(scope="module", params=NAMES)
def case(request):
    return ref.load(request.param)


def _check(got, reference, name):
    failures = ref.compare(got, reference)
    if failures:
        pytest.fail(f"{name}: the engine no longer gives the reference values:\n  "
                    + "\n  ".join(failures) + f"\n{REGENERATE}", pytrace=False)


def test_engine_gives_the_reference_values(case):
    _check(ref.compute(case), case["expected"], case["case"])


def test_the_configuration_loads_unchanged(case):
    """The stored state is what the engine uses (already wrapped into the
    box, unit quaternions), and every case has contacts."""
    system = ref.system_of(case)
    for name in ref.STATE_ARRAYS:
        stored = np.asarray(case["state"][name], dtype=np.float64)
        assert np.array_equal(getattr(system, name), stored.reshape(
            getattr(system, name).shape)), name
    assert system.offset == case["state"]["offset"] != 0.0
    assert case["expected"]["contacts"] == case["expected"]["sample_contacts"] >= 7


@pytest.mark.parametrize("field", ["k_e", "k_d"])
def test_one_part_in_a_million_of_a_constant_fails(field):
    """The test is sensitive: ``k_e`` or ``k_d`` times ``1 + 1e-6`` puts every
    case outside the tolerance, through the same ``compare`` as the real
    test. (Printed with -s: the deviations.)"""
    for name in NAMES:
        case = ref.load(name)
        scene = ref.scene_of(case)
        got = ref.compute(case, **{field: getattr(scene, field) * (1.0 + 1e-6)})
        deviations = ref.deviations(got, case["expected"])
        worst = max(deviations[q] for q in ("force", "torque", "pressure_tensor"))
        print(f"{name}: {field} x (1 + 1e-6): force {deviations['force']:.3g}, "
              f"torque {deviations['torque']:.3g}, stress "
              f"{deviations['pressure_tensor']:.3g} (tolerance {ref.RTOL:g})")
        assert ref.compare(got, case["expected"]), name
        # not by a hair: five decades above the tolerance
        assert worst > 1e5 * ref.RTOL, (name, deviations)


def test_rounding_alone_stays_within_the_tolerance(case):
    """The particles numbered anew (both species backwards): another pair
    list order, every pair solved from the other side (``lam -> 1 - lam``),
    every sum in another order. Only rounding differs; it must pass the same
    comparison, with a decade to spare (measured: at most 6e-15)."""
    got = ref.compute(case, order=ref.reversed_order(case["scene"]["N"]))
    assert not ref.compare(got, case["expected"])
    deviations = ref.deviations(got, case["expected"])
    assert max(deviations.values()) < 0.1 * ref.RTOL, deviations


def _separation(case, i, j):
    """``(r, n)``: ``r = r_j - r_i`` of the Lees–Edwards minimum image
    (docs/model.md, section 2), whose image of ``j`` lies ``n`` boxes below."""
    length = ref.scene_of(case).box_length
    offset = case["state"]["offset"]
    pos = np.asarray(case["state"]["pos"], dtype=np.float64)
    r = pos[j] - pos[i]
    image = round(r[1] / length)
    r[1] -= image * length
    r[0] -= image * offset
    r[0] -= length * round(r[0] / length)
    r[2] -= length * round(r[2] / length)
    return r, image


def _closed_form(case, i, j):
    """Force on ``i`` and torques on ``i`` and ``j`` of the pair ``(i, j)``
    with parallel axes (or spheres), written out from docs/model.md:
    homothetic spheroids (same ``alpha``, same axis ``u``) have
    ``delta = sqrt(r . A_i r) / (1 + s)``, ``s = d_j / d_i``, with
    ``A_i = u u^T / a_i^2 + (1 - u u^T) / b_i^2`` (spheres: ``|r| / (R_i +
    R_j)``), ``grad delta = A_i r / ((1 + s) sqrt(r . A_i r))`` and the
    contact point ``r_i + r / (1 + s)``. ``r`` is the Lees–Edwards minimum
    image: ``j``'s image ``n`` boxes below sits ``n`` offsets back in ``x``
    and moves slower by ``n gammadot L``. Returns ``(F_i, T_i, T_j, V)``."""
    scene = ref.scene_of(case)
    state = case["state"]
    vel, omega = (np.asarray(state[k], dtype=np.float64) for k in ("vel", "omega"))
    length = scene.box_length
    d = [1.0 if k % 2 == 0 else 1.4 for k in (i, j)]
    a_i, b_i = scene.semi_axes(d[0])
    s = d[1] / d[0]
    r, image = _separation(case, i, j)
    if scene.is_sphere:
        shape = np.eye(3) / a_i ** 2
    else:
        w, x, y, z = np.asarray(state["quat"], dtype=np.float64)[i]
        u = np.array([w * w + x * x - y * y - z * z, 2 * (x * y + w * z), 2 * (x * z - w * y)])
        shape = np.outer(u, u) / a_i ** 2 + (np.eye(3) - np.outer(u, u)) / b_i ** 2
    norm = math.sqrt(r @ shape @ r)
    delta = norm / (1.0 + s)
    assert delta < 1.0
    grad = shape @ r / ((1.0 + s) * norm)
    arm_i = r / (1.0 + s)
    arm_j = arm_i - r
    v_image = vel[j] - np.array([image * scene.gammadot * length, 0.0, 0.0])
    contact_velocity = (vel[i] + np.cross(omega[i], arm_i)
                        - v_image - np.cross(omega[j], arm_j))
    force = -scene.k_e * (1.0 - delta) * grad - scene.k_d * contact_velocity
    assert not scene.capped
    return (force, np.cross(arm_i, force), np.cross(arm_j, -force),
            0.5 * scene.k_e * (1.0 - delta) ** 2, r)


@pytest.mark.parametrize("name", [n for n in NAMES if n.endswith(("pairs",
                                                                  "pairs_screened"))])
def test_stored_values_obey_the_force_law(name):
    """Physics check of the file itself: in the hand-placed pair cases each
    pair is alone, and the pairs with parallel axes (spheres, or homothetic
    spheroids) have a closed-form contact. Their stored forces and torques,
    the elastic energy, the contact count and the pressure tensor (of all
    pairs: the others enter through their stored forces, Newton's third law
    checked) follow from docs/model.md, within the rounding tolerance."""
    case = ref.load(name)
    expected = case["expected"]
    scene = ref.scene_of(case)
    n = scene.N
    force, torque = expected["force"], expected["torque"]
    fmax = np.abs(force).max()
    tmax = np.abs(torque).max()
    pairs = ref.ALIGNED_PAIRS if not scene.is_sphere else tuple(range(n // 2))
    energy = 0.0
    touching = 0
    virial = np.zeros((3, 3))
    for p in range(n // 2):
        i, j = 2 * p, 2 * p + 1
        if p == ref.APART_PAIR:
            assert not force[i].any() and not force[j].any()
            assert not torque[i].any() and not torque[j].any()
            continue
        touching += 1
        # each pair alone: Newton's third law for the stored totals
        assert np.abs(force[i] + force[j]).max() <= ref.RTOL * fmax
        if p in pairs:
            f, t_i, t_j, v, r = _closed_form(case, i, j)
            assert np.abs(force[i] - f).max() <= ref.RTOL * fmax, p
            assert np.abs(torque[i] - t_i).max() <= ref.RTOL * tmax, p
            assert np.abs(torque[j] - t_j).max() <= ref.RTOL * tmax, p
            energy += v
        else:
            r = _separation(case, i, j)[0]
        virial += np.outer(-r, force[i])
    assert expected["contacts"] == touching
    if scene.is_sphere:
        assert abs(expected["elastic_energy"] - energy) <= ref.RTOL * energy
    state = case["state"]
    vel = np.asarray(state["vel"], dtype=np.float64)
    pos = np.asarray(state["pos"], dtype=np.float64)
    mass = np.array([1.0 if k % 2 == 0 else 1.4 ** 3 for k in range(n)])
    nonaffine = vel - np.outer(scene.gammadot * pos[:, 1], [1.0, 0.0, 0.0])
    kinetic = np.einsum("i,ia,ib->ab", mass, nonaffine, nonaffine)
    tensor = (kinetic + virial) / scene.box_length ** 3
    assert (np.abs(expected["pressure_tensor"] - tensor).max()
            <= ref.RTOL * np.abs(tensor).max())
