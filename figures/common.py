"""What every figure shares: loading the datasets, one visual language.

A figure module has one function, ``draw(data) -> matplotlib Figure``, where
``data`` is a ``FigureData``: the aggregated runs, their extrapolations and
the jamming densities. Figures only read these datasets.

Visual language: shear rates coloured from low (dark) to high (light) on one
log-scaled colour map in every figure; one marker per aspect ratio; panel
letters (a), (b), ...; widths for a two-column paper; vector PDF plus PNG.
A panel whose data the scale did not produce says so instead of failing.
"""
import dataclasses
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

COLUMN_WIDTH = 3.4  # inches, one column of a two-column paper
PAGE_WIDTH = 7.0
RATE_CMAP = "viridis"
MARKERS = ["o", "s", "^", "v", "D", "<", ">", "p", "h", "*", "X", "P"]

LABELS = {
    "gammadot": r"$\dot\gamma$",
    "phi": r"$\phi$",
    "alpha": r"$\alpha$",
    "eta": r"$\sigma/\dot\gamma$",
    "p": r"$p$",
    "v_over_w": r"$v/\omega$",
    "W": r"$W$",
    "frac_T": r"$T/\langle v_C^2\rangle$",
    "frac_X": r"$X/\langle v_C^2\rangle$",
    "frac_R": r"$R/\langle v_C^2\rangle$",
    "gRT": r"$g_{RT}$",
    "vC_over_gammadot": r"$v_C/\dot\gamma$",
    "wz_over_gammadot": r"$-\omega_z/\dot\gamma$",
}

plt.rcParams.update({
    "font.size": 8, "axes.labelsize": 9, "legend.fontsize": 6.5,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.markersize": 3.5,
    "errorbar.capsize": 1.5, "savefig.dpi": 200, "figure.dpi": 100,
})


@dataclasses.dataclass
class FigureData:
    runs: xr.Dataset
    extrapolations: xr.Dataset
    phi_J: xr.Dataset

    @property
    def rates(self):
        return np.unique(self.runs["gammadot"].values)

    def phi_J_of(self, alpha):
        """The phi_J(alpha) the runs used (rounded to the run grid), or None."""
        if "alpha" not in self.phi_J.dims:
            return None
        match = np.isclose(self.phi_J["alpha"].values, alpha)
        if not match.any():
            return None
        return float(self.phi_J["phi_J_used"].values[match][0])

    def select(self, **scene):
        """Runs matching the scene values (mu defaults to inf, N to the most
        common N), sorted by shear rate."""
        from analysis.aggregate import select

        scene.setdefault("mu", math.inf)
        if "N" not in scene:
            values, counts = np.unique(self.runs["N"].values, return_counts=True)
            scene["N"] = int(values[np.argmax(counts)]) if values.size else 0
        return select(self.runs, **scene)


def load(runs_path, extrapolations_path, phi_J_paths):
    with xr.open_dataset(runs_path, engine="netcdf4") as runs:
        runs = runs.load()
    with xr.open_dataset(extrapolations_path, engine="netcdf4") as ex:
        ex = ex.load()
    parts = []
    for path in phi_J_paths:
        with xr.open_dataset(path, engine="netcdf4") as part:
            parts.append(part.load())
    phi_J = xr.concat(parts, dim="alpha") if parts else xr.Dataset()
    return FigureData(runs, ex, phi_J)


def rate_color(gammadot, rates):
    """Colour of a shear rate on the shared log-scaled map."""
    rates = np.asarray(rates, dtype=float)
    lo, hi = np.log10(rates.min()), np.log10(rates.max())
    t = 0.5 if hi == lo else (np.log10(gammadot) - lo) / (hi - lo)
    return plt.get_cmap(RATE_CMAP)(0.05 + 0.85 * t)


def alpha_marker(alpha, alphas):
    alphas = sorted(float(a) for a in alphas)
    return MARKERS[alphas.index(float(alpha)) % len(MARKERS)] if alpha in alphas else "o"


def rate_label(gammadot):
    mantissa, exponent = f"{gammadot:.0e}".split("e")
    return rf"$\dot\gamma={mantissa}\times10^{{{int(exponent)}}}$" if mantissa != "1" \
        else rf"$\dot\gamma=10^{{{int(exponent)}}}$"


def panels(count, columns=None, width=PAGE_WIDTH, aspect=0.8):
    columns = columns or count
    rows = math.ceil(count / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(width, width / columns * aspect * rows),
                             squeeze=False, constrained_layout=True)
    axes = axes.ravel()
    for ax in axes[count:]:
        ax.set_visible(False)
    for k, ax in enumerate(axes[:count]):
        if count > 1:
            ax.text(0.03, 0.95, f"({chr(ord('a') + k)})", transform=ax.transAxes,
                    va="top", ha="left", fontweight="bold")
    return fig, list(axes[:count])


def no_data(ax, what):
    """Mark a panel whose data this scale did not produce."""
    ax.text(0.5, 0.5, f"no data at this scale:\n{what}", transform=ax.transAxes,
            ha="center", va="center", color="0.4", fontsize=7)


def has(ds, name):
    return name in ds and ds.sizes.get("run", 1) > 0 and np.isfinite(ds[name].values).any()


def errorbar(ax, x, ds, name, scale=None, **style):
    """``ds[name]`` with its error bars against ``x``; ``scale`` multiplies
    both (e.g. ``-1/gammadot``)."""
    y = np.asarray(ds[name].values, dtype=float)
    err = np.asarray(ds[f"{name}_err"].values, dtype=float) if f"{name}_err" in ds \
        else None
    if scale is not None:
        y = y * scale
        err = None if err is None else err * np.abs(scale)
    return ax.errorbar(x, y, yerr=err, **style)


def plot_against_phi(ax, data, name, alpha, rates, mu=math.inf, phi_min=0.0,
                     scale_by_rate=False, **style):
    """One curve of ``name`` against phi for each shear rate; returns whether
    anything was drawn."""
    drawn = False
    for g in rates:
        sel = data.select(alpha=alpha, gammadot=g, mu=mu)
        sel = sel.isel(run=np.flatnonzero(sel["phi"].values >= phi_min - 1e-12))
        if not has(sel, name):
            continue
        sel = sel.sortby("phi")
        errorbar(ax, sel["phi"].values, sel, name, scale=(1 / g if scale_by_rate else None),
                 color=rate_color(g, data.rates), label=rate_label(g), **style)
        drawn = True
    ax.set_xlabel(LABELS["phi"])
    ax.set_ylabel(LABELS.get(name, name))
    return drawn


def phi_J_line(ax, data, alpha):
    phi = data.phi_J_of(alpha)
    if phi is not None:
        ax.axvline(phi, color="0.3", ls="--", lw=0.8)


def plot_against_rate(ax, data, name, alpha, phi, scale=None, N=None, **style):
    """``name`` against gammadot at one (alpha, phi); ``scale`` is a function
    of the rates giving the factor (e.g. ``lambda g: 1/g``)."""
    kw = {} if N is None else {"N": N}
    sel = data.select(alpha=alpha, phi=phi, **kw)
    if not has(sel, name):
        return False
    g = sel["gammadot"].values
    errorbar(ax, g, sel, name, scale=None if scale is None else scale(g), **style)
    ax.set_xscale("log")
    ax.set_xlabel(LABELS["gammadot"])
    ax.set_ylabel(LABELS.get(name, name))
    return True


def fit_curve(ax, data, name, alpha, phi, N=None, sign=1.0, print_value=False, **style):
    """The fitted ``Q0 + a gammadot^b`` from the extrapolations, if any."""
    ex = data.extrapolations
    needed = [f"{name}_0", f"{name}_a", f"{name}_b"]
    if not all(k in ex for k in needed):
        return None
    point = {"alpha": alpha, "phi": phi, "mu": math.inf}
    if N is not None:
        point["N"] = N
    try:
        sel = ex.sel(point, method="nearest")
        if "N" in sel.dims:
            sel = sel.isel(N=0) if N is None else sel
    except (KeyError, ValueError):
        return None
    q0, a, b = (float(sel[k].values) for k in needed)
    if not all(np.isfinite([q0, a, b])):
        return None
    g = np.geomspace(data.rates.min() / 3, data.rates.max(), 100)
    ax.plot(g, sign * (q0 + a * g ** b), lw=0.8, **style)
    if print_value:
        err = float(sel[f"{name}_0_err"].values)
        ax.text(0.05, 0.08, rf"$[{LABELS.get(name, name).strip('$')}]_0 = {sign * q0:.3g}"
                rf"\pm{err:.1g}$", transform=ax.transAxes, fontsize=7)
    return q0


def save(fig, pdf, png):
    fig.savefig(pdf)
    fig.savefig(png)
    plt.close(fig)
