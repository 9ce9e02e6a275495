"""Fig. 7: v/w against phi from the figure's density floor up (spec.PHI_MIN)
at alpha = 1.02: the default model (mu = inf, filled, solid) against the
capped one (open, dashed), same shear rates, dashed line at phi_J(1.02); the
legend sits above the axes."""
import math

import numpy as np

from . import spec
from .common import alpha_marker, no_data, panels, phi_J_line, plot_against_phi

ALPHA = spec.ELLIPSOID_ALPHA


def draw(data):
    phi_min = spec.PHI_MIN["fig7"]
    fig, (ax,) = panels(1, width=3.4, aspect=0.95)
    rates = data.rates
    mus = sorted(float(m) for m in np.unique(data.runs["mu"].values) if np.isfinite(m))
    marker = alpha_marker(ALPHA)
    drawn = plot_against_phi(ax, data, "v_over_w", ALPHA, rates, mu=math.inf,
                             phi_min=phi_min, ls="-", lw=0.8)
    ax.plot([], [], "k-", marker=marker, lw=0.8, label=r"$\mu=\infty$")
    for mu in mus:
        if plot_against_phi(ax, data, "v_over_w", ALPHA, rates, mu=mu, phi_min=phi_min,
                            labelled=False, mfc="none", ls="--", lw=0.8):
            drawn = True
            ax.plot([], [], "k--", marker=marker, mfc="none", lw=0.8, label=rf"$\mu={mu:g}$")
    if drawn:
        phi_J_line(ax, data, ALPHA)
        ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.01), ncol=3, fontsize=5.5)
    else:
        no_data(ax, "v/w at alpha 1.02")
    return fig
