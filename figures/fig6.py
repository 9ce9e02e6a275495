"""Fig. 6: values extrapolated to gammadot -> 0 at phi_J(alpha) against alpha:
W0 (a, alpha > 1), [v/w]0 (b), T0, X0, R0 (c, alpha > 1), -[wz/gammadot]0 (d).
Filled points with error bars: converged fits; open points: fits that did
not converge. Stars: the study's published values, at alpha = 1.02 in a-c
(S6, S5, S4) and the spheres' 1/2 in d (S10)."""
import numpy as np

from .common import (LABELS, LABELS_0, extrapolation, legend, no_data, panels,
                     plot_extrapolated, study_last, study_mark, study_value)

#: (panel quantity, study row, aspect ratio) of the study's published values.
STUDY_VALUES = {"W": ("S6", 1.02), "v_over_w": ("S5", 1.02),
                "wz_over_gammadot": ("S10", 1.0), "frac_T": ("S4", 1.02),
                "frac_X": ("S4", 1.02), "frac_R": ("S4", 1.02)}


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
    unconverged = 0
    for ax, name, sign, subset in ((a, "W", 1, ellipsoids), (b, "v_over_w", 1, alphas),
                                   (d, "wz_over_gammadot", -1, alphas)):
        row, at = STUDY_VALUES[name]
        reference = sign * study_value(row, name)
        xs, fits = _fits(data, name, subset)
        if xs:  # the study's value also sets the range: a guide when no fit converged
            unconverged += plot_extrapolated(ax, xs, fits, sign=sign, marker="o", color="k",
                                             reference=reference)
        else:
            no_data(ax, f"{name} extrapolated")
        study_mark(ax, reference, x=at,
                   label="study: spheres 1/2" if at == 1.0 else rf"study, $\alpha={at:g}$")
        ax.set_xlabel(LABELS["alpha"])
        ax.set_ylabel(LABELS_0[name])
        _span(ax, subset)
    drawn = False
    fractions = ("frac_T", "frac_X", "frac_R")
    for k, name in enumerate(fractions):
        xs, fits = _fits(data, name, ellipsoids)
        if xs:
            unconverged += plot_extrapolated(c, xs, fits, marker="osd"[k], color=f"C{k}",
                                             label=LABELS_0[name])
            drawn = True
    for k, name in enumerate(fractions):  # after every series has set the range
        row, at = STUDY_VALUES[name]
        study_mark(c, study_value(row, name), x=at, color=f"C{k}",
                   label=rf"study: {LABELS_0[name]}, $\alpha={at:g}$")
    if not drawn:
        no_data(c, "extrapolated fractions")
    _span(c, ellipsoids)
    if unconverged:
        d.plot([], [], "ko", mfc="none", ls="none", label="open: fit not converged")
    for ax in (a, b, c, d):
        handles, labels = study_last(*ax.get_legend_handles_labels())
        legend(ax, handles=handles, labels=labels)
    c.set_xlabel(LABELS["alpha"])
    c.set_ylabel(r"fraction of $\langle v_C^2\rangle$ at $\dot\gamma\to0$")
    return fig
