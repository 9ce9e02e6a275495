"""Tests of engine/measure.py: the sample kernels against numpy references and
against the engine's own pair forces; group selection; summaries."""
import numpy as np
import pytest

from engine import Scene, System
from engine import measure, specialise
from engine.forces import cross_block_pair_forces
from engine.records import new_scratch
from engine.integrate import symmetry_axes


def _system(alpha, seed=3):
    scene = Scene(N=64, alpha=alpha, phi=0.62, gammadot=1e-2, seed=seed)
    system = System.create(scene, relax=False)
    rng = np.random.default_rng(seed)
    system.vel[:, 0] = scene.gammadot * system.pos[:, 1]
    system.vel += 0.01 * rng.normal(size=system.vel.shape)
    system.omega = 0.02 * rng.normal(size=system.omega.shape)
    return scene, system


def _minimum_image(pos, i, j, box, offset):
    r = pos[j] - pos[i]
    image_y = np.floor(r[1] / box + 0.5)
    r[1] -= image_y * box
    r[0] -= image_y * offset
    r[0] -= box * np.floor(r[0] / box + 0.5)
    r[2] -= box * np.floor(r[2] / box + 0.5)
    return r, image_y


def _sphere_reference(scene, system):
    """Brute-force numpy version of the sphere sums over all pairs."""
    n = scene.N
    radius = system.particles.semi_major
    box = system.box_length
    virial = np.zeros((3, 3))
    contacts = vt2 = vtr = vr2 = dissipated = elastic_energy = 0.0
    for i in range(n):
        for j in range(i + 1, n):
            r, image_y = _minimum_image(system.pos, i, j, box, system.offset)
            sigma = radius[i] + radius[j]
            dist = np.linalg.norm(r)
            delta = dist / sigma
            if delta >= 1.0:
                continue
            normal = r / dist
            f_el = -scene.k_e * (1 - delta) * r / (dist * sigma)
            arm_i = radius[i] / sigma * r
            arm_j = arm_i - r
            v_ij = system.vel[i] - system.vel[j]
            v_ij[0] += image_y * scene.gammadot * box
            v_r = np.cross(system.omega[i], arm_i) - np.cross(system.omega[j], arm_j)
            f_dis = -scene.k_d * (v_ij + v_r)
            if scene.capped:
                fn = f_dis @ normal
                tangential = f_dis - fn * normal
                limit = scene.mu * np.linalg.norm(f_el)
                if np.linalg.norm(tangential) > limit:
                    tangential *= limit / np.linalg.norm(tangential)
                f_dis = fn * normal + tangential
            virial += np.outer(-r, f_el + f_dis)
            contacts += 1
            vt2 += v_ij @ v_ij
            vtr += v_ij @ v_r
            vr2 += v_r @ v_r
            dissipated -= f_dis @ (v_ij + v_r)
            elastic_energy += 0.5 * scene.k_e * (1 - delta) ** 2
    v_na = system.vel.copy()
    v_na[:, 0] -= scene.gammadot * system.pos[:, 1]
    kinetic = np.einsum("i,ia,ib->ab", system.particles.mass, v_na, v_na)
    return {"pressure_tensor": (kinetic + virial) / box ** 3, "contacts": contacts,
            "vT2": vt2, "vTR": vtr, "vR2": vr2, "power_dissipated": dissipated,
            "elastic_energy": elastic_energy / n,
            "v2": np.mean(np.sum(v_na ** 2, axis=1)),
            "w2": np.mean(np.sum(system.omega ** 2, axis=1)),
            "wz": np.mean(system.omega[:, 2])}


@pytest.mark.parametrize("mu", [np.inf, 0.2])
def test_sphere_sample_matches_numpy_reference(mu):
    scene, system = _system(1.0)
    scene = scene.replace(mu=mu)
    sample = measure.Sampler(scene).sample(system)
    reference = _sphere_reference(scene, system)
    assert reference["contacts"] > 50
    for name, value in reference.items():
        np.testing.assert_allclose(sample[name], value, rtol=1e-10, atol=1e-14,
                                   err_msg=name)
    tensor = reference["pressure_tensor"]
    assert sample["p"] == pytest.approx(np.trace(tensor) / 3)
    assert sample["sigma"] == pytest.approx(-tensor[0, 1])
    assert sample["power_in"] == pytest.approx(-tensor[0, 1] * scene.gammadot
                                               * scene.box_length ** 3)
    if not scene.capped:
        assert sample["power_dissipated"] == pytest.approx(
            scene.k_d * (sample["vT2"] + 2 * sample["vTR"] + sample["vR2"]))


def test_spheroid_sample_matches_engine_pair_forces():
    scene, system = _system(1.6)
    p = system.particles
    axis = np.empty((scene.N, 3))
    symmetry_axes(system.quat, axis)
    npairs = system.partner.shape[0]
    lam_before = system.pair_lam.copy()
    sample = measure.Sampler(scene).sample(system)
    np.testing.assert_array_equal(system.pair_lam, lam_before)  # measuring changes nothing
    # every pair listed as crossing two blocks: its terms are stored
    scratch = new_scratch(scene.N, npairs, np.array([0, scene.N // 2, scene.N]),
                          np.arange(npairs), True)
    specialise.call(cross_block_pair_forces, system._pairs(system.pair_lam.copy()),
                    system._configuration()._replace(axis=axis), system._bodies,
                    system._params, scratch, True, False)
    virial = np.zeros((3, 3))
    for k in range(npairs):
        r, _ = _minimum_image(system.pos, system._first[k], system.partner[k],
                              system.box_length, system.offset)
        virial += np.outer(-r, scratch.pair_force[k])
    v_na = system.vel.copy()
    v_na[:, 0] -= scene.gammadot * system.pos[:, 1]
    kinetic = np.einsum("i,ia,ib->ab", p.mass, v_na, v_na)
    np.testing.assert_allclose(sample["pressure_tensor"],
                               (kinetic + virial) / scene.box_length ** 3,
                               rtol=1e-9, atol=1e-14)
    energy, contacts = system.elastic_energy()
    assert sample["contacts"] == contacts > 50
    assert sample["elastic_energy"] == pytest.approx(energy / scene.N, rel=1e-9)
    assert sample["power_dissipated"] == pytest.approx(
        scene.k_d * (sample["vT2"] + 2 * sample["vTR"] + sample["vR2"]), rel=1e-10)
    # body-frame angular velocity: w~ = R^T w
    w, x, y, z = system.quat.T
    rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                    [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                    [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    body = np.einsum("abi,ia->ib", rot, system.omega)
    np.testing.assert_allclose(sample["wbody2"], np.mean(body ** 2, axis=0), rtol=1e-10)
    kinetic_energy = 0.5 * (np.sum(p.mass * np.sum(v_na ** 2, axis=1))
                            + np.sum(p.inertia_axial * body[:, 0] ** 2
                                     + p.inertia_transverse * (body[:, 1] ** 2
                                                               + body[:, 2] ** 2)))
    assert sample["kinetic_energy"] == pytest.approx(kinetic_energy / scene.N, rel=1e-10)


def test_groups_not_asked_for_are_neither_computed_nor_returned(monkeypatch):
    scene, system = _system(1.0)
    full = measure.Sampler(scene).sample(system)

    real_call = measure.specialise.call

    def guarded(kernel, *args):
        if kernel is measure.pair_rows:
            raise AssertionError("pair kernel called for a velocity-only sample")
        return real_call(kernel, *args)

    monkeypatch.setattr(measure.specialise, "call", guarded)
    only = measure.Sampler(scene, ("velocity",)).sample(system)
    assert set(only) == {"v2", "w2", "wz"}
    for name in only:
        assert only[name] == full[name]
    monkeypatch.undo()
    assert measure.series_names(scene, "all") == [n for n in measure.SERIES
                                                   if n != "wbody2"]
    assert "power_balance" not in measure.summary_names("stress")


def test_unknown_group_is_refused():
    with pytest.raises(ValueError, match="unknown measurement group 'pressure'"):
        measure.normalise_groups("stress,pressure")
    assert measure.normalise_groups("energy, stress") == ("stress", "energy")
    assert measure.normalise_groups(["all"]) == measure.GROUPS


def test_summaries_are_functions_of_the_averaged_series():
    scene = Scene(N=64, alpha=1.6, phi=0.62, gammadot=1e-2)
    rng = np.random.default_rng(5)
    n = 256
    series = {"p": 1 + 0.1 * rng.normal(size=n), "sigma": 0.5 + 0.1 * rng.normal(size=n),
              "power_in": 2 + rng.normal(size=n), "v2": 4 + rng.normal(size=n),
              "w2": 16 + rng.normal(size=n), "wz": -0.005 + 1e-4 * rng.normal(size=n),
              "wbody2": np.abs(1 + 0.1 * rng.normal(size=(n, 3))),
              "contacts": 160 + rng.normal(size=n), "vT2": 3 + 0.1 * rng.normal(size=n),
              "vTR": -1 + 0.1 * rng.normal(size=n), "vR2": 2 + 0.1 * rng.normal(size=n),
              "power_dissipated": 2 + rng.normal(size=n),
              "elastic_energy": 1e-3 + 1e-5 * rng.normal(size=n),
              "kinetic_energy": 1e-4 + 1e-6 * rng.normal(size=n)}
    s = measure.summarise(series, scene, "all")
    assert set(s) == set(measure.summary_names("all"))
    m = {k: np.mean(v, axis=0) for k, v in series.items()}
    assert s["eta"][0] == pytest.approx(m["sigma"] / scene.gammadot)
    assert s["v_over_w"][0] == pytest.approx(np.sqrt(m["v2"] / m["w2"]))
    total = m["vT2"] + 2 * m["vTR"] + m["vR2"]
    assert s["frac_X"][0] == pytest.approx(2 * m["vTR"] / total)
    assert s["frac_T"][0] + s["frac_X"][0] + s["frac_R"][0] == pytest.approx(1.0)
    assert s["gRT"][0] == pytest.approx(m["vTR"] / np.sqrt(m["vT2"] * m["vR2"]))
    assert s["vC_over_gammadot"][0] == pytest.approx(
        np.sqrt(total / m["contacts"]) / scene.gammadot)
    assert s["z"][0] == pytest.approx(2 * m["contacts"] / scene.N)
    wb = np.sqrt(m["wbody2"])
    assert s["W"][0] == pytest.approx((wb[1] + wb[2]) / (2 * wb[0]))
    for name, (value, error, block, reliable) in s.items():
        assert np.isfinite(value) and error > 0, name
    sphere = measure.summarise({k: v for k, v in series.items() if k != "wbody2"},
                               scene.replace(alpha=1.0), "velocity")
    assert np.isnan(sphere["W"][0])
