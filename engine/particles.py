"""Per-particle constants of a scene (docs/model.md, section 1)."""
import dataclasses

import numpy as np

from .scene import SIZE_RATIO


@dataclasses.dataclass(frozen=True)
class Particles:
    """Structure of arrays, one entry per particle.

    Even-numbered particles are small (``d = 1``), odd-numbered ones big
    (``d = 1.4``), so that numbering particles along space (see
    ``engine.prepare.random_state``) keeps both sizes everywhere. Mass is proportional to volume (``m = d^3``). Moments of
    inertia of a uniform solid spheroid about its centre, body frame (axis 1
    along the symmetry axis): ``I1 = 2 m b^2 / 5``, ``I2 = I3 = m (a^2 + b^2) / 5``.
    """

    diameter: np.ndarray
    semi_major: np.ndarray
    semi_minor: np.ndarray
    mass: np.ndarray
    inertia_axial: np.ndarray
    inertia_transverse: np.ndarray

    @classmethod
    def of(cls, scene):
        n = scene.N
        diameter = np.where(np.arange(n) % 2 == 0, 1.0, SIZE_RATIO)
        a, b = scene.semi_axes(diameter)
        mass = diameter ** 3
        return cls(diameter=diameter, semi_major=a, semi_minor=b, mass=mass,
                   inertia_axial=0.4 * mass * b * b,
                   inertia_transverse=0.2 * mass * (a * a + b * b))
