"""Fig. 8: v/gammadot (a) and w/gammadot (b) against gammadot for spheres at
phi_J(1.00) and alpha = 1.02 at phi_J(1.02)."""
from .common import no_data, panels, plot_against_rate

ALPHAS = ((1.0, "o", "none"), (1.02, "s", None))


def draw(data):
    fig, (a, b) = panels(2)
    for ax, name, label in ((a, "v", r"$v/\dot\gamma$"), (b, "w", r"$\omega/\dot\gamma$")):
        drawn = False
        for alpha, marker, face in ALPHAS:
            phi = data.phi_J_of(alpha)
            if phi is not None:
                drawn |= plot_against_rate(ax, data, name, alpha, phi, scale=lambda g: 1 / g,
                                           marker=marker, mfc=face, ls="-", lw=0.8,
                                           label=rf"$\alpha={alpha:.2f}$")
        ax.set_ylabel(label)
        if drawn:
            ax.set_yscale("log")
            ax.legend(loc="best")
        else:
            no_data(ax, f"{name} at phi_J")
    return fig
