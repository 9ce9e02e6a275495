"""Fig. 6: values extrapolated to gammadot -> 0 at phi_J(alpha) against alpha:
W0 (a, alpha > 1), [v/w]0 (b), T0, X0, R0 (c, alpha > 1), -[wz/gammadot]0 (d).
Filled points with error bars: usable fits (converged, inside the quantity's
physical range, an error narrower than it); a caption gives the rates they
come from and, where the comparison's gate (the study's A1..A4) says these
rates do not reach it, that they are not the study's gammadot -> 0 values
(above the panels where it is the same for all with fits, else in each
legend). Open points: where no
fit is usable, the value at the lowest rate reached, labelled so. Stars:
the study's published values, at alpha = 1.02 in a-c (S6, S5, S4) and the
spheres' 1/2 in d (S10)."""
import numpy as np

from .common import (LABELS, LABELS_0, legend, limit_check, limits_caption, lowest_handle,
                     no_data, panels, plot_limits, study_last, study_mark, study_value)

#: (panel quantity, study row, aspect ratio) of the study's published values.
STUDY_VALUES = {"W": ("S6", 1.02), "v_over_w": ("S5", 1.02),
                "wz_over_gammadot": ("S10", 1.0), "frac_T": ("S4", 1.02),
                "frac_X": ("S4", 1.02), "frac_R": ("S4", 1.02)}
#: The study's trend in alpha behind each panel: its needs are the gate.
TRENDS = {"W": "A1", "v_over_w": "A2", "frac_T": "A3", "frac_X": "A3", "frac_R": "A3",
          "wz_over_gammadot": "A4"}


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
    panel = {a: ("W", 1, ellipsoids), b: ("v_over_w", 1, alphas),
             c: ("frac_T", 1, ellipsoids), d: ("wz_over_gammadot", -1, alphas)}
    shown = {}
    for ax, (name, sign, subset) in panel.items():
        names = ("frac_T", "frac_X", "frac_R") if ax is c else (name,)
        fits, lowest = [], []
        for k, each in enumerate(names):
            more = plot_limits(ax, data, each, subset, sign=sign, marker="osd"[k],
                               color=f"C{k}" if ax is c else "k")
            fits += more[0]
            lowest += more[1]
        if not fits and not lowest:
            no_data(ax, "extrapolated fractions" if ax is c else f"{name} extrapolated")
        for k, each in enumerate(names):  # after every series has set the range
            row, at = STUDY_VALUES[each]
            study_mark(ax, sign * study_value(row, each), x=at,
                       color=f"C{k}" if ax is c else "0.6",
                       label="study: spheres 1/2" if at == 1.0 else
                       rf"study: {LABELS_0[each]}, $\alpha={at:g}$" if ax is c else
                       rf"study, $\alpha={at:g}$")
        ax.set_xlabel(LABELS["alpha"])
        ax.set_ylabel(r"fraction of $\langle v_C^2\rangle$ at $\dot\gamma\to0$" if ax is c
                      else LABELS_0[name])
        _span(ax, subset)
        shown[ax] = (fits, lowest, names)
    captions = {ax: limits_caption(fits, limit_check(TRENDS[names[0]]))
                for ax, (fits, _, names) in shown.items()}
    # The rates behind the values and the gate: said once above the panels
    # where every panel with fits has the same, else at the head of each legend.
    shared = set(captions.values()) - {""}
    shared = shared.pop().replace("\n", ": ", 1).replace("\n", " ") \
        if len(shared) == 1 else None
    if shared:
        fig.suptitle(shared, fontsize=7)
    for ax, (fits, lowest, names) in shown.items():
        handles, labels = study_last(*ax.get_legend_handles_labels())
        if lowest:
            handles.append(lowest_handle(lowest))
            labels.append(handles[-1].get_label())
        caption = None if shared else captions[ax] or None
        legend(ax, outside="below", handles=handles, labels=labels, title=caption,
               title_fontsize=6.5, alignment="left")
    return fig
