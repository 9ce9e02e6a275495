"""Fig. 2: shear viscosity sigma/gammadot (log y) against phi (a) and against
phi/phi_J(alpha) (b), for alpha = 1.00 (open circles) and 1.02 (filled
squares) at three shear rates spanning the range; dashed lines at phi_J (a)
and at phi/phi_J = 1 (b); one key below the panels: colour = rate, marker =
alpha."""
from . import spec
from .common import (LABELS, alpha_style, errorbar, has, key_handles, no_data, panels,
                     phi_J_line, rate_color)

ALPHAS = spec.SWEPT_ALPHAS


def draw(data):
    fig, (a, b) = panels(2)
    rates = data.rates
    spanning = sorted({rates[0], rates[len(rates) // 2], rates[-1]}) if rates.size else []
    drawn_a = drawn_b = False
    for alpha in ALPHAS:
        phi_J = data.phi_J_of(alpha)
        for g in spanning:
            sel = data.select(alpha=alpha, gammadot=g).sortby("phi")
            if not has(sel, "eta"):
                continue
            style = dict(color=rate_color(g, rates), ls="-", lw=0.8,
                         **alpha_style(alpha, ALPHAS))
            errorbar(a, sel["phi"].values, sel, "eta", **style)
            drawn_a = True
            if phi_J is not None:
                errorbar(b, sel["phi"].values / phi_J, sel, "eta", **style)
                drawn_b = True
        phi_J_line(a, data, alpha)
    if drawn_b:
        phi_J_line(b, data, None, x=1.0)
    for ax in (a, b):
        ax.set_yscale("log")
        ax.set_ylabel(LABELS["eta"])
    if not drawn_a:
        no_data(a, "viscosity of alpha 1.00, 1.02")
    if not drawn_b:
        no_data(b, "viscosity with phi_J of alpha 1.00, 1.02")
    a.set_xlabel(LABELS["phi"])
    b.set_xlabel(r"$\phi/\phi_J(\alpha)$")
    if drawn_a:  # below the panels, clear of the data
        handles = key_handles(data, spanning, ALPHAS)
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles))
    return fig
