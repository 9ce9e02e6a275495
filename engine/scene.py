"""The scene: a frozen, validated description of one simulation.

Units (docs/model.md, section 4.4): length ``d_s`` (small diameter), energy ``k_e``,
mass ``m_s``, time ``t0 = d_s sqrt(m_s / k_e)``.
"""
import dataclasses
import math

#: Diameter of the big particles relative to the small ones.
SIZE_RATIO = 1.4
INTEGRATORS = ("heun", "verlet")
MIN_PARTICLES = 8


class SceneError(ValueError):
    """A scene parameter is out of its allowed range (one-line message)."""


@dataclasses.dataclass(frozen=True)
class Scene:
    """Everything that determines a run, besides its length.

    Attributes:
        N: number of particles, even; half small (d = 1), half big (d = 1.4)
            (even- and odd-numbered).
        alpha: aspect ratio ``d1/d2 >= 1`` of the prolate spheroids (1 = spheres).
        phi: packing fraction, in (0, 1).
        gammadot: shear rate in 1/t0 (0 = no shear).
        mu: cap on the tangential dissipative force relative to the elastic one
            (``inf`` = no cap, the default model).
        k_e: elastic stiffness (the energy unit, 1).
        k_d: dissipation coefficient (default 1/2).
        dt: time step in t0.
        integrator: ``"heun"`` (two force evaluations a step) or ``"verlet"``
            (one).
        contact_tolerance: stopping tolerance of the contact solver, on the
            Perram–Wertheim parameter ``lam``.
        skin: neighbour-list skin in d_s.
        seed: seed of the random initial state.
    """

    N: int = 1024
    alpha: float = 1.0
    phi: float = 0.65
    gammadot: float = 1e-4
    mu: float = math.inf
    k_e: float = 1.0
    k_d: float = 0.5
    dt: float = 0.1
    integrator: str = "heun"
    contact_tolerance: float = 1e-10
    skin: float = 0.2
    seed: int = 1

    def __post_init__(self):
        def fail(name, allowed):
            raise SceneError(f"scene: {name} = {getattr(self, name)!r} is out of range: "
                             f"{allowed}")

        for name in ("alpha", "phi", "gammadot", "mu", "k_e", "k_d", "dt",
                     "contact_tolerance", "skin"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                fail(name, "it must be a number")
            if math.isnan(value):
                fail(name, "it must not be NaN")
            object.__setattr__(self, name, float(value))
        for name in ("N", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) and not (
                    isinstance(value, float) and value.is_integer()):
                fail(name, "it must be an integer")
            object.__setattr__(self, name, int(value))

        if self.N < MIN_PARTICLES or self.N % 2:
            fail("N", f"it must be even and at least {MIN_PARTICLES}")
        if not (1.0 <= self.alpha < math.inf):
            fail("alpha", "the aspect ratio must be >= 1 and finite")
        if not (0.0 < self.phi < 1.0):
            fail("phi", "the packing fraction must lie in (0, 1)")
        if not (0.0 <= self.gammadot < math.inf):
            fail("gammadot", "the shear rate must be >= 0 and finite")
        if not (self.mu >= 0.0):
            fail("mu", "the cap must be >= 0 (inf for none)")
        if not (0.0 < self.k_e < math.inf):
            fail("k_e", "the stiffness must be > 0 and finite")
        if not (0.0 <= self.k_d < math.inf):
            fail("k_d", "the dissipation coefficient must be >= 0 and finite")
        if not (0.0 < self.dt < math.inf):
            fail("dt", "the time step must be > 0")
        if self.integrator not in INTEGRATORS:
            fail("integrator", f"it must be one of {', '.join(INTEGRATORS)}")
        if not (0.0 < self.contact_tolerance <= 0.1):
            fail("contact_tolerance", "it must lie in (0, 0.1]")
        if not (0.0 < self.skin < math.inf):
            fail("skin", "the neighbour-list skin must be > 0")
        if self.seed < 0:
            fail("seed", "it must be >= 0")
        reach = 2.0 * self.semi_axes(SIZE_RATIO)[0] + self.skin
        if self.box_length <= 2.0 * reach:
            raise SceneError(
                f"scene: N = {self.N} is too small: the box (L = {self.box_length:.3g}) "
                f"must be longer than twice the neighbour reach 2 a_big + skin = "
                f"{reach:.3g} at alpha = {self.alpha:g}, phi = {self.phi:g}")

    # -- derived quantities ------------------------------------------------------
    @property
    def box_length(self):
        """``L`` from ``phi = N pi (d_s^3 + d_b^3) / (12 L^3)``."""
        return (self.N * math.pi * (1.0 + SIZE_RATIO ** 3) / (12.0 * self.phi)) ** (1 / 3)

    def semi_axes(self, diameter):
        """Semi-axes ``(a, b)`` of a spheroid of nominal diameter ``d``:
        ``a = alpha^(2/3) d / 2``, ``b = alpha^(-1/3) d / 2`` (volume of the
        sphere of diameter ``d``)."""
        return (0.5 * diameter * self.alpha ** (2.0 / 3.0),
                0.5 * diameter * self.alpha ** (-1.0 / 3.0))

    @property
    def is_sphere(self):
        return self.alpha == 1.0

    @property
    def capped(self):
        return math.isfinite(self.mu)

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def as_dict(self):
        return dataclasses.asdict(self)
