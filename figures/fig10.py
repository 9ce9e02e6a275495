"""Fig. 10: gRT against phi from the figure's density floor up (spec.PHI_MIN):
spheres at their reference rate (big open circles, spec.SPHERES_REFERENCE_RATE
or the nearest run) and alpha = 1.02 at several rates, dashed line at
phi_J(1.02); the study's gRT0(1.02) = -0.045 at gammadot -> 0 (S7) as a star
at phi_J(1.02), where it was measured."""
from . import spec
from .common import LABELS, legend, no_data, panels, phi_J_line, plot_against_phi, \
    plot_spheres_reference, study_last, study_mark, study_value

ALPHA = spec.ELLIPSOID_ALPHA


def draw(data):
    phi_min = spec.PHI_MIN["fig10"]
    fig, (ax,) = panels(1, width=3.4)
    drawn = plot_against_phi(ax, data, "gRT", ALPHA, data.rates, phi_min=phi_min, ls="-",
                             lw=0.8)
    drawn |= plot_spheres_reference(ax, data, "gRT", phi_min)
    ax.set_xlabel(LABELS["phi"])
    ax.set_ylabel(LABELS["gRT"])
    if drawn:
        phi_J_line(ax, data, ALPHA)
        phi_J = data.phi_J_of(ALPHA)
        if phi_J is not None:
            study_mark(ax, study_value("S7", "gRT"), x=phi_J,
                       label=r"study: $g_{RT}$ at $\phi_J$, $\dot\gamma\to0$")
        handles, labels = study_last(*ax.get_legend_handles_labels())
        legend(ax, handles=handles, labels=labels, title=r"$\alpha=1.02$:",
               title_fontsize=6.5)
    else:
        no_data(ax, "gRT")
    return fig
