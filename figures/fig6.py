"""Fig. 6: values extrapolated to gammadot -> 0 at phi_J(alpha) against alpha:
W0 (a), [v/w]0 (b), T0, X0, R0 (c, alpha > 1), -[wz/gammadot]0 (d)."""
import math

import numpy as np

from .common import LABELS, no_data, panels


def _extrapolated(data, name, alphas):
    ex = data.extrapolations
    xs, ys, es = [], [], []
    if f"{name}_0" not in ex:
        return xs, ys, es
    for alpha in alphas:
        phi = data.phi_J_of(alpha)
        if phi is None:
            continue
        try:
            sel = ex.sel(alpha=alpha, phi=phi, mu=math.inf, method="nearest")
        except (KeyError, ValueError):
            continue
        if "N" in sel.dims:
            sel = sel.isel(N=0)
        value = float(sel[f"{name}_0"].values)
        if np.isfinite(value) and abs(float(sel["alpha"]) - alpha) < 1e-9 \
                and abs(float(sel["phi"]) - phi) < 1e-9:
            xs.append(alpha)
            ys.append(value)
            es.append(float(sel[f"{name}_0_err"].values))
    return xs, ys, es


def draw(data):
    fig, (a, b, c, d) = panels(4, columns=2, aspect=0.75)
    alphas = sorted(float(x) for x in np.unique(data.runs["alpha"].values))
    for ax, name, sign, subset in ((a, "W", 1, [x for x in alphas if x > 1]),
                                   (b, "v_over_w", 1, alphas),
                                   (d, "wz_over_gammadot", -1, alphas)):
        xs, ys, es = _extrapolated(data, name, subset)
        if xs:
            ax.errorbar(xs, sign * np.array(ys), yerr=es, marker="o", color="k", lw=0.8)
        else:
            no_data(ax, f"{name} extrapolated")
        ax.set_xlabel(LABELS["alpha"])
        ax.set_ylabel(LABELS.get(name, name) + r"$_0$")
    drawn = False
    for k, name in enumerate(("frac_T", "frac_X", "frac_R")):
        xs, ys, es = _extrapolated(data, name, [x for x in alphas if x > 1])
        if xs:
            c.errorbar(xs, ys, yerr=es, marker="osd"[k], lw=0.8, label=name[-1] + r"$_0$")
            drawn = True
    if drawn:
        c.legend(loc="best")
    else:
        no_data(c, "extrapolated fractions")
    c.set_xlabel(LABELS["alpha"])
    c.set_ylabel("fraction of " + r"$\langle v_C^2\rangle$")
    return fig
