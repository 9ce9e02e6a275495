"""Fig. 8: v/gammadot (a) and w/gammadot (b) against gammadot (log-log) for
spheres at phi_J(1.00) and alpha = 1.02 at phi_J(1.02)."""
from .common import LABELS, alpha_color, no_data, panels, plot_against_rate

ALPHAS = ((1.0, "o", "none"), (1.02, "s", None))


def draw(data):
    fig, (a, b) = panels(2)
    alphas = [x for x, _, _ in ALPHAS]
    for ax, name in ((a, "v"), (b, "w")):
        drawn = False
        for alpha, marker, face in ALPHAS:
            phi = data.phi_J_of(alpha)
            drawn |= plot_against_rate(ax, data, name, alpha, phi, scale=lambda g: 1 / g,
                                       marker=marker, mfc=face, ls="-", lw=0.8,
                                       color=alpha_color(alpha, alphas),
                                       label=rf"$\alpha={alpha:.2f}$, $\phi_J={phi:.3f}$"
                                       if phi is not None else None)
        ax.set_ylabel(LABELS[f"{name}_over_gammadot"])
        ax.set_yscale("log")
        if drawn:
            ax.legend(loc="best")
        else:
            no_data(ax, f"{name} at phi_J")
    return fig
