"""Fig. 5: pressure against gammadot (log-log) at phi_J(alpha) for spheres
(big open circles) and every alpha > 1 (a); phi_J against alpha (b)."""
import numpy as np

from .common import (LABELS, alpha_color, alpha_marker, no_data, panels,
                     plot_against_rate)


def draw(data):
    fig, (a, b) = panels(2)
    alphas = sorted(float(x) for x in np.unique(data.runs["alpha"].values))
    drawn = False
    for alpha in alphas:
        phi = data.phi_J_of(alpha)
        sphere = abs(alpha - 1.0) < 1e-9
        drawn |= plot_against_rate(a, data, "p", alpha, phi,
                                   marker="o" if sphere else alpha_marker(alpha, alphas),
                                   ms=8 if sphere else 3.5, mfc="none" if sphere else None,
                                   color=alpha_color(alpha, alphas), ls="-", lw=0.8,
                                   label=rf"$\alpha={alpha:g}$" + (" (spheres)" if sphere
                                                                   else ""))
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel(LABELS["gammadot"])
    a.set_ylabel(LABELS["p"] + r" at $\phi_J(\alpha)$")
    if drawn:
        a.legend(loc="best")
    else:
        no_data(a, "p at phi_J")
    b.set_xlabel(LABELS["alpha"])
    b.set_ylabel(LABELS["phi_J"])
    if "phi_J" in data.phi_J and data.phi_J.sizes.get("alpha", 0):
        ds = data.phi_J.sortby("alpha")
        err = ds["phi_J_err"].values if "phi_J_err" in ds else None
        b.errorbar(ds["alpha"].values, ds["phi_J"].values, yerr=err, marker="o", color="k",
                   ls="-", lw=0.8)
    else:
        no_data(b, "phi_J")
    return fig
