"""Fig. 7: v/w against phi >= 0.58 at alpha = 1.02: the default model
(mu = inf, filled) against the capped one (open), same shear rates."""
import math

import numpy as np

from .common import no_data, panels, plot_against_phi


def draw(data):
    fig, (ax,) = panels(1, width=3.4)
    rates = data.rates
    mus = sorted(float(m) for m in np.unique(data.runs["mu"].values) if np.isfinite(m))
    drawn = plot_against_phi(ax, data, "v_over_w", 1.02, rates, mu=math.inf, phi_min=0.58,
                             marker="o", ls="-", lw=0.8)
    for mu in mus:
        drawn |= plot_against_phi(ax, data, "v_over_w", 1.02, rates, mu=mu, phi_min=0.58,
                                  marker="s", mfc="none", ls="--", lw=0.8)
        ax.plot([], [], "ks--", mfc="none", label=rf"$\mu={mu:g}$")
    ax.plot([], [], "ko-", label=r"$\mu=\infty$")
    if drawn:
        ax.legend(loc="best")
    else:
        no_data(ax, "v/w at alpha 1.02")
    return fig
