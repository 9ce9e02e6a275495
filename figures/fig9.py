"""Fig. 9: vC/gammadot against gammadot for spheres and alpha = 1.02 at their
respective phi_J (a) and at phi = 0.648 for both (b)."""
from .common import no_data, panels, plot_against_rate

ALPHAS = ((1.0, "o", "none"), (1.02, "s", None))


def draw(data):
    fig, (a, b) = panels(2)
    for ax, fixed in ((a, None), (b, 0.648)):
        drawn = False
        for alpha, marker, face in ALPHAS:
            phi = fixed if fixed is not None else data.phi_J_of(alpha)
            if phi is not None:
                drawn |= plot_against_rate(ax, data, "vC_over_gammadot", alpha, phi,
                                           marker=marker, mfc=face, ls="-", lw=0.8,
                                           label=rf"$\alpha={alpha:.2f}$, $\phi={phi:.3f}$")
        if drawn:
            ax.set_yscale("log")
            ax.legend(loc="best")
        else:
            no_data(ax, "vC at " + ("phi_J" if fixed is None else f"phi {fixed}"))
    return fig
