"""The pipeline's three aggregated datasets, read one way for the comparison
(``analysis.compare``) and the figures (``figures.common``).

- ``runs.nc``: the runs, a table along ``run`` (``analysis.aggregate``);
  :meth:`Datasets.select` picks a scene (``mu`` defaults to inf, ``N`` to
  the most common ``N``);
- ``extrapolations.nc``: the fits ``X = X_0 + X_a gammadot^X_b`` of
  ``analysis.fits``; :meth:`Datasets.fit` gives the fit of one quantity at one
  ``(alpha, phi, mu, N)`` as a :class:`Fit`, with the shear rates behind it
  and whether it can stand for the ``gammadot -> 0`` value at all
  (:attr:`Fit.problem`);
- ``phi_J.nc``: the jamming densities; :meth:`Datasets.phi_J_of` is the
  value the runs used, :meth:`Datasets.phi_J_entry` the whole entry
  (determined or configured, its error, the shear rates behind it).

Aspect ratios are matched to 1e-9 (absolute), densities and rates to 1e-9
(relative), ``mu = inf`` exactly. No numba, no matplotlib.
"""
import dataclasses
import functools
import math

import numpy as np
import xarray as xr

from .aggregate import open_runs, select
from .fits import fit_variable, power_law

#: Aspect ratios equal to this (absolute) are the same.
ALPHA_ATOL = 1e-9

#: What a fitted ``gammadot -> 0`` value may be, by quantity: ``(lo, hi,
#: width)``. A value outside ``[lo, hi]`` is not physical; an error as large
#: as ``width`` (``hi - lo``, or the natural scale where the range is open:
#: the contact fractions add up to 1) says nothing. Where no width is given,
#: the scale is that of the values fitted (``Fit.value_scale``): an error as
#: large as every one of them says nothing either. ``T``, ``R`` are means
#: of squares (``>= 0``; ``T`` may exceed 1 since ``X`` is negative), ``gRT``
#: a correlation coefficient, ``W``, ``v/w`` and ``p`` ratios and a
#: pressure of positive quantities (docs/model.md, section 5).
PHYSICAL_RANGES = {
    "frac_T": (0.0, math.inf, 1.0),
    "frac_R": (0.0, math.inf, 1.0),
    "frac_X": (-math.inf, math.inf, 1.0),
    "gRT": (-1.0, 1.0, 2.0),
    "W": (0.0, math.inf, None),
    "v_over_w": (0.0, math.inf, None),
    "p": (0.0, math.inf, None),
}


def index_of(values, value):
    """Index of ``value`` in the coordinate ``values`` (inf exactly, alpha to
    1e-9 absolute, others 1e-9 relative), or None."""
    values = np.asarray(values, dtype=float)
    if np.isinf(value):
        hit = np.flatnonzero(values == value)
    else:
        hit = np.flatnonzero(np.isclose(values, value, rtol=1e-9, atol=1e-12))
    return int(hit[0]) if hit.size else None


def _range_text(lo, hi):
    return f"{lo:g}..{hi:g}"


def rate_text(gammadot):
    """A shear rate as the tables and notes print it (1e-04)."""
    return f"{gammadot:.0e}"


def rate_range(rates):
    """Shear rates as a range (1e-04..1e-02), one rate alone, or ""."""
    rates = sorted(set(float(g) for g in rates if np.isfinite(g)))
    if not rates:
        return ""
    if len(rates) == 1:
        return rate_text(rates[0])
    return f"{rate_text(rates[0])}..{rate_text(rates[-1])}"


@dataclasses.dataclass(frozen=True)
class Fit:
    """The fit ``Q0 + a gammadot^b`` of ``variable`` at one scene, from
    extrapolations.nc, with the shear rates of the runs behind it."""

    variable: str
    alpha: float
    phi: float
    mu: float
    N: int
    Q0: float
    Q0_err: float
    a: float
    b: float
    converged: bool
    rates: tuple = ()
    #: points whose error is flagged unreliable (docs/errors.md; their fit's
    #: errors carry the Birge factor, analysis/fits.py)
    unreliable: int = 0
    #: the largest ``|Q|`` of the points fitted (nan if unknown): the width
    #: of a quantity whose physical range gives none
    value_scale: float = math.nan

    def curve(self, gammadot):
        """The fitted curve at ``gammadot``."""
        return power_law(gammadot, self.Q0, self.a, self.b)

    def where(self):
        return f"alpha {self.alpha:g}, phi {self.phi:g}"

    @property
    def problem(self):
        """Why the fit cannot stand for the ``gammadot -> 0`` value ("" if it
        can): it did not converge, its value is outside the quantity's
        physical range, or its error is as wide as that range."""
        what = f"the fit of {self.variable} at {self.where()}"
        if not self.converged:
            return f"{what} did not converge"
        lo, hi, width = PHYSICAL_RANGES.get(self.variable, (-math.inf, math.inf, None))
        if not lo <= self.Q0 <= hi:
            return (f"{what} gives {self.Q0:.3g} +- {self.Q0_err:.2g}, outside its physical "
                    f"range {_range_text(lo, hi)}: not determined")
        if width is not None and np.isfinite(self.Q0_err) and self.Q0_err >= width:
            return (f"{what} gives {self.Q0:.3g} +- {self.Q0_err:.2g}, an error as wide as "
                    f"its physical range ({width:g}): not determined")
        if (width is None and np.isfinite(self.Q0_err) and np.isfinite(self.value_scale)
                and self.Q0_err >= self.value_scale):
            return (f"{what} gives {self.Q0:.3g} +- {self.Q0_err:.2g}, an error as large as "
                    f"the values fitted (at most {self.value_scale:.3g}): not determined")
        return ""

    @property
    def usable(self):
        return not self.problem


@dataclasses.dataclass(frozen=True)
class PhiJ:
    """One entry of phi_J.nc: the determined (or configured) value, its
    error, the value the runs used, and the shear rates behind it (none
    when configured)."""

    alpha: float
    value: float
    err: float
    used: float
    configured: bool
    rates: tuple = ()


class Datasets:
    """runs.nc, extrapolations.nc and phi_J.nc as the comparison and the
    figures read them."""

    def __init__(self, runs, extrapolations, phi_J):
        self.runs, self.extrapolations, self.phi_J = runs, extrapolations, phi_J

    @functools.cached_property
    def N(self):
        """The most common N of the runs (0 if there are none)."""
        values, counts = np.unique(self.runs["N"].values, return_counts=True)
        return int(values[np.argmax(counts)]) if values.size else 0

    @property
    def rates(self):
        """Every shear rate of the runs, sorted."""
        return np.unique(self.runs["gammadot"].values)

    def select(self, **scene):
        """The runs of a scene (``mu`` defaults to inf, ``N`` to the most
        common N), sorted by shear rate."""
        scene.setdefault("mu", math.inf)
        scene.setdefault("N", self.N)
        return select(self.runs, **scene)

    def rates_of(self, variable, alpha, phi, mu=math.inf, N=None):
        """The shear rates of the runs at one scene where ``variable`` is finite."""
        return self._finite(variable, alpha, phi, mu, N)[0]

    def _finite(self, variable, alpha, phi, mu, N):
        """``(rates, values)`` of the runs at one scene where ``variable`` is
        finite (both empty where it is not recorded)."""
        runs = self.select(alpha=alpha, phi=phi, mu=mu, N=self.N if N is None else N)
        if variable not in runs:
            return (), np.empty(0)
        values = runs[variable].values
        ok = np.isfinite(values)
        return tuple(float(g) for g in runs["gammadot"].values[ok]), values[ok]

    def _phi_J_index(self, alpha):
        if "alpha" not in self.phi_J.dims or "phi_J" not in self.phi_J:
            return None
        hit = np.flatnonzero(np.isclose(self.phi_J["alpha"].values, alpha, rtol=0,
                                        atol=ALPHA_ATOL))
        return int(hit[0]) if hit.size else None

    def phi_J_of(self, alpha):
        """phi_J(alpha) as the runs used it (``phi_J_used``), or None."""
        entry = self.phi_J_entry(alpha)
        return None if entry is None else entry.used

    def phi_J_entry(self, alpha):
        """The :class:`PhiJ` of ``alpha``, or None. The rates behind a
        determined value are those recorded in phi_J.nc (``gammadot_lowest``,
        ``gammadot_highest``), else those of the runs at ``alpha`` away from
        ``phi_J`` (the scans, not the ladder at ``phi_J``)."""
        k = self._phi_J_index(alpha)
        if k is None:
            return None
        ds = self.phi_J

        def value(name, default=math.nan):
            return float(ds[name].values[k]) if name in ds else default

        phi_J = value("phi_J")
        used = value("phi_J_used", phi_J)
        configured = bool(ds["configured"].values[k]) if "configured" in ds else False
        rates = ()
        if not configured:
            lo, hi = value("gammadot_lowest"), value("gammadot_highest")
            if np.isfinite(lo) and np.isfinite(hi):
                rates = tuple(sorted({lo, hi}))
            else:
                runs = self.select(alpha=alpha)
                away = ~np.isclose(runs["phi"].values, used, rtol=1e-9, atol=0)
                pool = runs["gammadot"].values[away] if away.any() \
                    else runs["gammadot"].values
                rates = tuple(float(g) for g in np.unique(pool))
        return PhiJ(float(ds["alpha"].values[k]), phi_J, value("phi_J_err"), used,
                    configured, rates)

    def fit(self, variable, alpha, phi, mu=math.inf, N=None):
        """The :class:`Fit` of ``variable`` at ``(alpha, phi, mu, N)`` (``N``
        defaults to the most common N of the runs), or None where
        extrapolations.nc has no finite fit there."""
        ex = self.extrapolations
        name = fit_variable(variable, "0")
        if name not in ex or phi is None:
            return None
        N = self.N if N is None else N
        point = {}
        for dim, value in (("alpha", alpha), ("phi", phi), ("mu", mu), ("N", N)):
            if dim not in ex[name].dims:
                continue
            k = index_of(ex[dim].values, value)
            if k is None:
                return None
            point[dim] = k
        sel = ex.isel(point)

        def part(key, default=math.nan):
            key = fit_variable(variable, key)
            return sel[key].values.item() if key in sel else default

        Q0 = float(part("0"))
        if not np.isfinite(Q0):
            return None
        rates, values = self._finite(variable, alpha, phi, mu, N)
        return Fit(variable, float(alpha), float(phi), float(mu), int(N), Q0,
                   float(part("0_err")), float(part("a")), float(part("b")),
                   bool(part("converged", True)), rates, int(part("unreliable", 0)),
                   float(np.abs(values).max()) if values.size else math.nan)


def load(runs_path, extrapolations_path, phi_J_paths):
    """The three datasets from their files (phi_J from one file per alpha,
    or none)."""
    runs = open_runs(runs_path)
    with xr.open_dataset(extrapolations_path, engine="netcdf4") as ex:
        ex = ex.load()
    parts = []
    for path in phi_J_paths:
        with xr.open_dataset(path, engine="netcdf4") as part:
            parts.append(part.load())
    phi_J = xr.concat(parts, dim="alpha") if parts else xr.Dataset()
    return Datasets(runs, ex, phi_J)
