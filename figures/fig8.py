"""Fig. 8: v/gammadot (a) and w/gammadot (b) against gammadot (log-log) for
spheres at phi_J(1.00) and alpha = 1.02 at phi_J(1.02)."""
from . import spec
from .common import LABELS, alpha_label, legend, no_data, panels, rate_curves

ALPHAS = spec.SWEPT_ALPHAS


def draw(data):
    fig, (a, b) = panels(2)
    for ax, name in ((a, "v"), (b, "w")):
        drawn = rate_curves(ax, data, name, ALPHAS, per_rate=True, ls="-", lw=0.8,
                            label=lambda alpha, phi: alpha_label(alpha) +
                            rf", $\phi_J={phi:.3f}$")
        ax.set_ylabel(LABELS[f"{name}_over_gammadot"])
        ax.set_yscale("log")
        if drawn:
            legend(ax)
        else:
            no_data(ax, f"{name} at phi_J")
    return fig
