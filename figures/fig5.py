"""Fig. 5: pressure against gammadot (log-log) at phi_J(alpha) for spheres
(big open circles) and every alpha > 1 (a); phi_J against alpha (b): open
where configured, filled with error bars where determined from p(gammadot)."""
import numpy as np

from .common import LABELS, alpha_label, legend, no_data, panels, rate_curves


def draw(data):
    fig, (a, b) = panels(2)
    alphas = sorted(float(x) for x in np.unique(data.runs["alpha"].values))
    drawn = rate_curves(a, data, "p", alphas, big_spheres=True, ls="-", lw=0.8,
                        label=lambda alpha, phi: alpha_label(alpha) + rf", $\phi_J={phi:.3f}$")
    a.set_yscale("log")
    a.set_ylabel(LABELS["p"] + r" at $\phi_J(\alpha)$")
    if drawn:
        legend(a)
    else:
        no_data(a, "p at phi_J")
    b.set_xlabel(LABELS["alpha"])
    b.set_ylabel(LABELS["phi_J"])
    if "phi_J" in data.phi_J and data.phi_J.sizes.get("alpha", 0):
        ds = data.phi_J.sortby("alpha")
        x, y = ds["alpha"].values, ds["phi_J"].values
        err = ds["phi_J_err"].values if "phi_J_err" in ds else np.full(x.shape, np.nan)
        configured = ds["configured"].values.astype(bool) if "configured" in ds \
            else ~np.isfinite(err)
        b.plot(x, y, color="k", lw=0.8)
        if (~configured).any():
            b.errorbar(x[~configured], y[~configured], yerr=err[~configured], marker="o",
                       color="k", ls="none", label=r"from $p\sim\dot\gamma^q$")
        if configured.any():
            b.plot(x[configured], y[configured], marker="o", mfc="w", color="k", ls="none",
                   label="configured")
        legend(b)
    else:
        no_data(b, "phi_J")
    return fig
