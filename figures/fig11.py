"""Fig. 11: at phi_J(alpha), against gammadot, one curve per alpha with its
fit Q0 + a gammadot^b (solid; dotted where the fit did not converge): W (a,
alpha > 1), v/w (b), and -wz/gammadot from the large-N runs (c)."""
import numpy as np

from .common import (alpha_color, alpha_marker, fit_curve, no_data, panels,
                     plot_against_rate)


def draw(data):
    fig, (a, b, c) = panels(3, aspect=0.9)
    N_values = np.unique(data.runs["N"].values)
    N_small, N_large = (int(N_values.min()), int(N_values.max())) if N_values.size \
        else (0, 0)
    alphas = sorted(float(x) for x in np.unique(data.runs["alpha"].values))
    for ax, name, N, sign, subset in (
            (a, "W", N_small, 1, [x for x in alphas if x > 1]),
            (b, "v_over_w", N_small, 1, alphas),
            (c, "wz_over_gammadot", N_large, -1, alphas)):
        drawn = False
        for alpha in subset:
            phi = data.phi_J_of(alpha)
            color = alpha_color(alpha, alphas)
            if plot_against_rate(ax, data, name, alpha, phi, N=N,
                                 scale=(lambda g: -np.ones_like(g)) if sign < 0 else None,
                                 marker=alpha_marker(alpha, alphas), color=color, ls="none",
                                 label=rf"$\alpha={alpha:g}$"):
                fit_curve(ax, data, name, alpha, phi, N=N, sign=sign, color=color)
                drawn = True
        if drawn:
            ax.legend(loc="best", title=f"$N={N}$" if name.startswith("wz") else None,
                      title_fontsize=6.5)
        else:
            no_data(ax, f"{name} at phi_J" + (f", N={N}" if name.startswith("wz") else ""))
    return fig
