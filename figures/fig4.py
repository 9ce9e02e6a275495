"""Fig. 4: fractions T, X, R of <vC^2> against phi >= 0.60: spheres at one
rate (open circles) and alpha = 1.02 at every rate."""
import numpy as np

from .common import errorbar, has, no_data, panels, plot_against_phi


def draw(data):
    fig, axes = panels(3, aspect=0.9)
    rates = data.rates
    reference = rates[np.argmin(np.abs(np.log(rates / 1e-5)))]
    for ax, name in zip(axes, ("frac_T", "frac_X", "frac_R")):
        drawn = plot_against_phi(ax, data, name, 1.02, rates, phi_min=0.60, marker="o",
                                 ls="-", lw=0.8)
        spheres = data.select(alpha=1.0, gammadot=reference).sortby("phi")
        spheres = spheres.isel(run=np.flatnonzero(spheres["phi"].values >= 0.60 - 1e-12))
        if has(spheres, name):
            errorbar(ax, spheres["phi"].values, spheres, name, marker="o", ms=6,
                     mfc="none", color="k", ls="none", label="spheres")
            drawn = True
        if not drawn:
            no_data(ax, name)
    axes[0].legend(loc="best")
    return fig
