"""Fig. 5: pressure against gammadot at phi_J(alpha) for every alpha (a);
phi_J against alpha (b)."""
import numpy as np

from .common import LABELS, alpha_marker, no_data, panels, plot_against_rate


def draw(data):
    fig, (a, b) = panels(2)
    alphas = sorted(float(x) for x in np.unique(data.runs["alpha"].values))
    drawn = False
    for alpha in alphas:
        phi = data.phi_J_of(alpha)
        if phi is None:
            continue
        sphere = alpha == 1.0
        drawn |= plot_against_rate(a, data, "p", alpha, phi, marker="o" if sphere else
                                   alpha_marker(alpha, alphas), ms=7 if sphere else 3.5,
                                   mfc="none" if sphere else None, ls="-", lw=0.8,
                                   label=rf"$\alpha={alpha:g}$")
    if drawn:
        a.set_yscale("log")
        a.legend(loc="best")
    else:
        no_data(a, "p at phi_J")
    if "phi_J" in data.phi_J and data.phi_J.sizes.get("alpha", 0):
        ds = data.phi_J.sortby("alpha")
        b.errorbar(ds["alpha"].values, ds["phi_J"].values, yerr=ds["phi_J_err"].values,
                   marker="o", color="k", ls="-", lw=0.8)
        b.set_xlabel(LABELS["alpha"])
        b.set_ylabel(r"$\phi_J$")
    else:
        no_data(b, "phi_J")
    return fig
