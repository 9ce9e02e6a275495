"""Fig. 2: shear viscosity sigma/gammadot (log y) against phi (a) and against
phi/phi_J(alpha) (b), for alpha = 1.00 (open) and 1.02 (filled) at three shear
rates spanning the range."""
from .common import (LABELS, alpha_marker, errorbar, has, no_data, panels, rate_color,
                     rate_label)

ALPHAS = (1.0, 1.02)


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
            style = dict(color=rate_color(g, rates), marker=alpha_marker(alpha, ALPHAS),
                         mfc="none" if alpha == 1.0 else None, ls="-", lw=0.8)
            label = rf"$\alpha={alpha:.2f}$, " + rate_label(g)
            errorbar(a, sel["phi"].values, sel, "eta", label=label, **style)
            drawn_a = True
            if phi_J is not None:
                errorbar(b, sel["phi"].values / phi_J, sel, "eta", **style)
                drawn_b = True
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
        handles, labels = a.get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=6)
    return fig
