"""Fig. 10: gRT against phi >= 0.50: spheres at one rate (open circles,
gammadot = 1e-5 or the nearest run) and alpha = 1.02 at several rates."""
import numpy as np

from .common import LABELS, errorbar, has, no_data, panels, plot_against_phi, rate_label


def draw(data):
    fig, (ax,) = panels(1, width=3.4)
    rates = data.rates
    drawn = plot_against_phi(ax, data, "gRT", 1.02, rates, phi_min=0.50, marker="o", ls="-",
                             lw=0.8)
    if rates.size:
        reference = rates[np.argmin(np.abs(np.log(rates / 1e-5)))]
        spheres = data.select(alpha=1.0, gammadot=reference).sortby("phi")
        spheres = spheres.isel(run=np.flatnonzero(spheres["phi"].values >= 0.50 - 1e-12))
        if has(spheres, "gRT"):
            errorbar(ax, spheres["phi"].values, spheres, "gRT", marker="o", ms=6, mfc="none",
                     color="k", ls="none", label="spheres, " + rate_label(reference))
            drawn = True
    ax.set_xlabel(LABELS["phi"])
    ax.set_ylabel(LABELS["gRT"])
    if drawn:
        ax.legend(loc="best")
    else:
        no_data(ax, "gRT")
    return fig
