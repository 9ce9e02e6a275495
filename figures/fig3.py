"""Fig. 3: v/w against phi for spheres (a) and alpha = 1.02 (b), dashed lines
at the respective phi_J; v/w at phi_J(1.02) against gammadot with its fit,
[v/w]0 printed with the rates of the fit (marked as not the study's
gammadot -> 0 value where the comparison's gate for S5 says so, or "no
usable fit") and the study's [v/w]0 (S5) as a star on the gammadot -> 0
edge (c); W against phi at alpha = 1.02, with the legend of shear rates (d)."""
from . import spec
from .common import (alpha_style, fit_caption, fit_curve, legend, limit_check, no_data,
                     note, panels, phi_J_line, plot_against_phi, plot_against_rate,
                     study_mark, study_value)

ALPHA = spec.ELLIPSOID_ALPHA


def draw(data):
    fig, (a, b, c, d) = panels(4, columns=2, aspect=0.75)
    rates = data.rates
    for ax, alpha in ((a, spec.SPHERE_ALPHA), (b, ALPHA)):
        if not plot_against_phi(ax, data, "v_over_w", alpha, rates, ls="-", lw=0.8):
            no_data(ax, f"v/w at alpha {alpha:.2f}")
        phi_J_line(ax, data, alpha)
    phi_J = data.phi_J_of(ALPHA)
    if not plot_against_rate(c, data, "v_over_w", ALPHA, phi_J, ls="none", color="k",
                             **alpha_style(ALPHA)):
        no_data(c, "v/w at phi_J(1.02)")
    else:
        fit = fit_curve(c, data, "v_over_w", ALPHA, phi_J, color="C3")
        value = study_value("S5", "v_over_w")
        study_mark(c, value, label=rf"study: $[v/\omega]_0={value:g}$ ($\dot\gamma\to0$)")
        legend(c)
        note(c, fit_caption(fit, limit_check("S5", "v_over_w"), r"[v/\omega]_0"))
    if plot_against_phi(d, data, "W", ALPHA, rates, ls="-", lw=0.8):
        legend(d)
    else:
        no_data(d, "W at alpha 1.02")
    phi_J_line(d, data, ALPHA)
    return fig
