"""Fig. 7: v/w against phi >= 0.58 at alpha = 1.02: the default model
(mu = inf, filled, solid) against the capped one (open, dashed), same shear
rates; the legend sits above the axes."""
import math

import numpy as np

from .common import no_data, panels, plot_against_phi


def draw(data):
    fig, (ax,) = panels(1, width=3.4, aspect=0.95)
    rates = data.rates
    mus = sorted(float(m) for m in np.unique(data.runs["mu"].values) if np.isfinite(m))
    drawn = plot_against_phi(ax, data, "v_over_w", 1.02, rates, mu=math.inf, phi_min=0.58,
                             marker="o", ls="-", lw=0.8)
    ax.plot([], [], "ko-", lw=0.8, label=r"$\mu=\infty$")
    for mu in mus:
        if plot_against_phi(ax, data, "v_over_w", 1.02, rates, mu=mu, phi_min=0.58,
                            labelled=False, marker="s", mfc="none", ls="--", lw=0.8):
            drawn = True
            ax.plot([], [], "ks--", mfc="none", lw=0.8, label=rf"$\mu={mu:g}$")
    if drawn:
        ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.01), ncol=3, fontsize=5.5)
    else:
        no_data(ax, "v/w at alpha 1.02")
    return fig
