"""Fig. 6: values extrapolated to gammadot -> 0 at phi_J(alpha) against alpha:
W0 (a, alpha > 1), [v/w]0 (b), T0, X0, R0 (c, alpha > 1), -[wz/gammadot]0 (d)
with the spheres' value 1/2 as a dotted reference. Filled points with error
bars: converged fits; open points: fits that did not converge."""
import numpy as np

from .common import (LABELS, LABELS_0, extrapolation, legend, no_data, panels,
                     plot_extrapolated, reference_line)


def _fits(data, name, alphas):
    xs, fits = [], []
    for alpha in alphas:
        fit = extrapolation(data, name, alpha, data.phi_J_of(alpha))
        if fit is not None:
            xs.append(alpha)
            fits.append(fit)
    return xs, fits


def _span(ax, alphas):
    """The alpha axis covers every alpha of the panel, drawn or not."""
    if alphas:
        lo, hi = min(alphas), max(alphas)
        pad = 0.05 * (hi - lo) if hi > lo else 0.05
        ax.set_xlim(lo - pad, hi + pad)


def draw(data):
    fig, (a, b, c, d) = panels(4, columns=2, aspect=0.75)
    alphas = sorted(float(x) for x in np.unique(data.runs["alpha"].values))
    ellipsoids = [x for x in alphas if x > 1]
    reference_line(d, 0.5, "spheres: 1/2")
    unconverged = 0
    for ax, name, sign, subset, reference in ((a, "W", 1, ellipsoids, None),
                                              (b, "v_over_w", 1, alphas, None),
                                              (d, "wz_over_gammadot", -1, alphas, 0.5)):
        xs, fits = _fits(data, name, subset)
        if xs:
            unconverged += plot_extrapolated(ax, xs, fits, sign=sign, reference=reference,
                                             marker="o", color="k")
        else:
            no_data(ax, f"{name} extrapolated")
        ax.set_xlabel(LABELS["alpha"])
        ax.set_ylabel(LABELS_0[name])
        _span(ax, subset)
    drawn = False
    for k, name in enumerate(("frac_T", "frac_X", "frac_R")):
        xs, fits = _fits(data, name, ellipsoids)
        if xs:
            unconverged += plot_extrapolated(c, xs, fits, marker="osd"[k], color=f"C{k}",
                                             label=LABELS_0[name])
            drawn = True
    if drawn:
        legend(c)
    else:
        no_data(c, "extrapolated fractions")
    _span(c, ellipsoids)
    if unconverged:
        d.plot([], [], "ko", mfc="none", ls="none", label="open: fit not converged")
    legend(d)
    c.set_xlabel(LABELS["alpha"])
    c.set_ylabel(r"fraction of $\langle v_C^2\rangle$ at $\dot\gamma\to0$")
    return fig
