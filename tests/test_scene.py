"""Scene validation and derived quantities (docs/model.md, sections 1 and 2)."""
import dataclasses
import math
import re

import pytest

from engine import Scene, SceneError

#: A valid small scene; each invalid case changes one field of it.
VALID = dict(N=64, alpha=1.5, phi=0.3, gammadot=1e-3, dt=0.05)


@pytest.mark.parametrize("name, value", [
    ("alpha", 0.99),
    ("alpha", -1.0),
    ("alpha", math.nan),
    ("alpha", math.inf),
    ("phi", 0.0),
    ("phi", -0.1),
    ("phi", 1.0),
    ("phi", 1.2),
    ("phi", math.nan),
    ("N", 63),
    ("N", 6),
    ("N", 0),
    ("N", 64.5),
    ("dt", 0.0),
    ("dt", -0.01),
    ("dt", math.nan),
    ("gammadot", -1e-4),
    ("gammadot", math.inf),
    ("mu", -0.5),
    ("mu", math.nan),
    ("integrator", "rk4"),
    ("integrator", "Heun "),
    ("contact_tolerance", 0.0),
    ("contact_tolerance", -1e-12),
    ("contact_tolerance", 0.5),
    ("k_e", 0.0),
    ("k_d", -0.5),
    ("skin", 0.0),
    ("seed", -1),
])
def test_invalid_value_raises_scene_error_naming_parameter(name, value):
    """Each out-of-range value raises SceneError with a one-line message that
    names the offending parameter (as ``name = value``)."""
    with pytest.raises(SceneError) as info:
        Scene(**{**VALID, name: value})
    message = str(info.value)
    assert "\n" not in message
    assert re.search(rf"\b{name} = ", message), message


@pytest.mark.parametrize("name, value", [("alpha", True), ("phi", "0.5"), ("N", "64")])
def test_non_numbers_are_rejected(name, value):
    """Booleans and strings are not accepted for numeric fields."""
    with pytest.raises(SceneError, match=rf"\b{name} = "):
        Scene(**{**VALID, name: value})


def test_scene_error_is_a_value_error():
    """Callers may catch SceneError as a ValueError."""
    assert issubclass(SceneError, ValueError)


@pytest.mark.parametrize("N, alpha, phi", [
    (8, 1.0, 0.6),      # L = 1.8, reach 2 * 0.7 + 0.2 = 1.6
    (16, 1.0, 0.6),     # L = 2.4
    (64, 2.5, 0.6),     # L = 4.7, long axes: reach 2 * 1.29 + 0.2 = 2.78
    (8, 2.5, 0.05),     # L = 5.4 < 2 * 2.78
])
def test_box_too_small_for_neighbour_search(N, alpha, phi):
    """A box not longer than twice the neighbour reach ``2 a_big + skin`` is
    refused with a one-line message naming N."""
    reach = 2.0 * 0.5 * 1.4 * alpha ** (2.0 / 3.0) + Scene.__dataclass_fields__["skin"].default
    box = (N * math.pi * (1.0 + 1.4 ** 3) / (12.0 * phi)) ** (1.0 / 3.0)
    assert box <= 2.0 * reach      # the case is what it claims to be
    with pytest.raises(SceneError) as info:
        Scene(N=N, alpha=alpha, phi=phi)
    message = str(info.value)
    assert "\n" not in message
    assert re.search(r"\bN = ", message), message


def test_box_limit_is_sharp():
    """Scenes just above the limit are accepted, just below refused."""
    # For spheres the reach is 2 * 0.7 + 0.2 = 1.6: limit L = 3.2.
    phi_limit = 8 * math.pi * (1.0 + 1.4 ** 3) / (12.0 * 3.2 ** 3)
    Scene(N=8, phi=phi_limit * 0.999)
    with pytest.raises(SceneError):
        Scene(N=8, phi=phi_limit * 1.001)


def test_ints_are_accepted_for_floats():
    """Integer values are accepted for float fields and stored as floats; an
    integral float is accepted for N."""
    scene = Scene(N=256.0, alpha=2, phi=0.3, gammadot=0, mu=1, k_e=1, k_d=0, dt=1,
                  skin=1, seed=3)
    for name in ("alpha", "phi", "gammadot", "mu", "k_e", "k_d", "dt", "skin",
                 "contact_tolerance"):
        assert type(getattr(scene, name)) is float, name
    assert type(scene.N) is int and scene.N == 256
    assert scene.alpha == 2.0 and scene.mu == 1.0 and scene.dt == 1.0


def test_infinite_mu_means_uncapped():
    """``mu = inf`` (the default) is valid and means no cap."""
    assert not Scene(N=64, phi=0.3).capped
    assert Scene(N=64, phi=0.3, mu=0.3).capped
    assert Scene(N=64, phi=0.3, mu=0.0).capped


def test_scene_is_frozen_and_replace_validates():
    """Fields cannot be assigned; ``replace`` validates the copy."""
    scene = Scene(**VALID)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.phi = 0.5
    assert scene.replace(dt=0.01).dt == 0.01
    with pytest.raises(SceneError, match=r"\bdt = "):
        scene.replace(dt=-1.0)


@pytest.mark.parametrize("N, phi", [(8, 0.01), (64, 0.3), (128, 0.6), (1024, 0.65),
                                    (65536, 0.648)])
def test_box_length_formula(N, phi):
    """``phi = N pi (1 + 1.4^3) / (12 L^3)`` (docs/model.md eq. (2.1))."""
    box = Scene(N=N, phi=phi).box_length
    assert N * math.pi * (1.0 + 1.4 ** 3) / (12.0 * box ** 3) == pytest.approx(
        phi, rel=1e-13)


def test_semi_axes_keep_the_volume():
    """``a b^2 = (d/2)^3`` and ``a/b = alpha`` (docs/model.md eqs. (1.1), (1.2))."""
    scene = Scene(N=64, alpha=2.3, phi=0.2)
    for d in (1.0, 1.4):
        a, b = scene.semi_axes(d)
        assert a / b == pytest.approx(2.3, rel=1e-14)
        assert a * b * b == pytest.approx((d / 2) ** 3, rel=1e-14)
    assert Scene(N=64, phi=0.2).is_sphere and not scene.is_sphere
