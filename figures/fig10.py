"""Fig. 10: gRT against phi >= 0.50: spheres at one rate (big open circles,
gammadot = 1e-5 or the nearest run) and alpha = 1.02 at several rates, dashed
line at phi_J(1.02)."""
from .common import LABELS, legend, no_data, panels, phi_J_line, plot_against_phi, \
    plot_spheres_reference

PHI_MIN = 0.50


def draw(data):
    fig, (ax,) = panels(1, width=3.4)
    drawn = plot_against_phi(ax, data, "gRT", 1.02, data.rates, phi_min=PHI_MIN, ls="-",
                             lw=0.8)
    drawn |= plot_spheres_reference(ax, data, "gRT", PHI_MIN)
    ax.set_xlabel(LABELS["phi"])
    ax.set_ylabel(LABELS["gRT"])
    if drawn:
        phi_J_line(ax, data, 1.02)
        legend(ax, title=r"$\alpha=1.02$:", title_fontsize=6.5)
    else:
        no_data(ax, "gRT")
    return fig
