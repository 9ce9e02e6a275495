"""Fig. 11: at phi_J(alpha), against gammadot, one curve per alpha with its
fit Q0 + a gammadot^b (solid; dotted where the fit is not usable): W (a,
alpha > 1), v/w (b), and -wz/gammadot from the large-N runs (c), with the
study's spheres' value 1/2 at gammadot -> 0 (S10) as a star on the left edge;
one legend for the figure."""
import numpy as np

from .common import (UNUSABLE, no_data, panels, rate_curves, study_mark, study_value,
                     unusable_handle)


def _label(alpha):
    return rf"$\alpha={alpha:g}$"


def draw(data):
    fig, (a, b, c) = panels(3, aspect=0.9)
    N_values = np.unique(data.runs["N"].values)
    N_small, N_large = (int(N_values.min()), int(N_values.max())) if N_values.size \
        else (0, 0)
    alphas = sorted(float(x) for x in np.unique(data.runs["alpha"].values))
    handles, unusable = {}, False
    for ax, name, N, sign, subset in (
            (a, "W", N_small, 1, [x for x in alphas if x > 1]),
            (b, "v_over_w", N_small, 1, alphas),
            (c, "wz_over_gammadot", N_large, -1, alphas)):
        drawn = rate_curves(ax, data, name, subset, N=N, sign=sign, fits=True, ls="none",
                            label=lambda alpha, phi: _label(alpha))
        large = name.startswith("wz")
        if not drawn:
            no_data(ax, f"{name} at phi_J" + (f", N={N}" if large else ""))
            continue
        if large:
            study_mark(ax, sign * study_value("S10", name),
                       label=r"study: spheres 1/2 ($\dot\gamma\to0$)")
            ax.set_title(f"$N={N}$", loc="right", fontsize=7)
        unusable |= any(fit is not None and not fit.usable for _, fit in drawn)
        for handle, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, handle)
    if handles:
        alpha_first = [_label(x) for x in alphas if _label(x) in handles]
        alpha_first += [k for k in handles if k not in alpha_first]
        fig.legend([handles[k] for k in alpha_first] +
                   ([unusable_handle()] if unusable else []),
                   alpha_first + ([UNUSABLE] if unusable else []),
                   loc="outside right upper")
    return fig
