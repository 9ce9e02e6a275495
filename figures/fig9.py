"""Fig. 9: vC/gammadot against gammadot (log-log) for spheres and
alpha = 1.02 at their respective phi_J (a) and at phi = 0.648 for both (b)."""
from . import spec
from .common import LABELS, alpha_label, legend, no_data, panels, rate_curves

ALPHAS = spec.SWEPT_ALPHAS
PHI_B = spec.FIG9_COMMON_PHI


def draw(data):
    fig, (a, b) = panels(2)
    for ax, phi_of in ((a, None), (b, lambda alpha: PHI_B)):
        drawn = rate_curves(ax, data, "vC_over_gammadot", ALPHAS, phi_of=phi_of, ls="-",
                            lw=0.8, label=lambda alpha, phi: alpha_label(alpha) +
                            rf", $\phi={phi:.3f}$")
        ax.set_yscale("log")
        if drawn:
            legend(ax)
        else:
            no_data(ax, "vC at " + ("phi_J" if phi_of is None else f"phi {PHI_B}"))
    return fig
