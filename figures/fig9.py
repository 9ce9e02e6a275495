"""Fig. 9: vC/gammadot against gammadot (log-log) for spheres and
alpha = 1.02 at their respective phi_J (a) and at phi = 0.648 for both (b)."""
from .common import LABELS, alpha_color, no_data, panels, plot_against_rate

ALPHAS = ((1.0, "o", "none"), (1.02, "s", None))


def draw(data):
    fig, (a, b) = panels(2)
    alphas = [x for x, _, _ in ALPHAS]
    for ax, fixed in ((a, None), (b, 0.648)):
        drawn = False
        for alpha, marker, face in ALPHAS:
            phi = fixed if fixed is not None else data.phi_J_of(alpha)
            drawn |= plot_against_rate(ax, data, "vC_over_gammadot", alpha, phi,
                                       marker=marker, mfc=face, ls="-", lw=0.8,
                                       color=alpha_color(alpha, alphas),
                                       label=rf"$\alpha={alpha:.2f}$, $\phi={phi:.3f}$"
                                       if phi is not None else None)
        ax.set_ylabel(LABELS["vC_over_gammadot"])
        ax.set_yscale("log")
        if drawn:
            ax.legend(loc="best")
        else:
            no_data(ax, "vC at " + ("phi_J" if fixed is None else f"phi {fixed}"))
    return fig
