"""Fig. 4: fractions T, X, R of <vC^2> against phi >= 0.60: spheres at one
rate (open circles, gammadot = 1e-5 or the nearest run) and alpha = 1.02 at
every rate; one legend for the figure."""
import numpy as np

from .common import LABELS, errorbar, has, no_data, panels, plot_against_phi, rate_label


def draw(data):
    fig, axes = panels(3, aspect=0.9)
    rates = data.rates
    reference = rates[np.argmin(np.abs(np.log(rates / 1e-5)))] if rates.size else None
    for ax, name in zip(axes, ("frac_T", "frac_X", "frac_R")):
        drawn = plot_against_phi(ax, data, name, 1.02, rates, phi_min=0.60, marker="o",
                                 ls="-", lw=0.8)
        ax.set_ylabel(LABELS[name])
        if reference is not None:
            spheres = data.select(alpha=1.0, gammadot=reference).sortby("phi")
            spheres = spheres.isel(run=np.flatnonzero(spheres["phi"].values >= 0.60 - 1e-12))
            if has(spheres, name):
                errorbar(ax, spheres["phi"].values, spheres, name, marker="o", ms=6,
                         mfc="none", color="k", ls="none",
                         label="spheres, " + rate_label(reference))
                drawn = True
        if not drawn:
            no_data(ax, name)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside right upper", fontsize=6)
    return fig
