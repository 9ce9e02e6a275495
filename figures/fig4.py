"""Fig. 4: fractions T, X, R of <vC^2> against phi from the figure's density
floor up (spec.PHI_MIN): spheres at their reference rate (big open circles,
spec.SPHERES_REFERENCE_RATE or the nearest run) and alpha = 1.02 at every
rate, dashed line at phi_J(1.02), the study's spheres at phi = 0.648 (S3) as
stars; one legend for the figure."""
from . import spec
from .common import LABELS, no_data, panels, phi_J_line, plot_against_phi, \
    plot_spheres_reference, study_last, study_mark, study_value

ALPHA = spec.ELLIPSOID_ALPHA
SPHERES_PHI = 0.648  # where the study states the spheres' split (S3)


def draw(data):
    phi_min = spec.PHI_MIN["fig4"]
    fig, axes = panels(3, aspect=0.9)
    for ax, name in zip(axes, ("frac_T", "frac_X", "frac_R")):
        drawn = plot_against_phi(ax, data, name, ALPHA, data.rates, phi_min=phi_min, ls="-",
                                 lw=0.8)
        drawn |= plot_spheres_reference(ax, data, name, phi_min)
        study_mark(ax, study_value("S3", name), x=SPHERES_PHI,
                   label=rf"study: spheres, $\phi={SPHERES_PHI:g}$")
        ax.set_ylabel(LABELS[name])
        if drawn:
            phi_J_line(ax, data, ALPHA)
        else:
            no_data(ax, name)
    handles, labels = study_last(*axes[0].get_legend_handles_labels())
    if handles:
        fig.legend(handles, labels, loc="outside right upper", title=r"$\alpha=1.02$:",
                   title_fontsize=6.5)
    return fig
