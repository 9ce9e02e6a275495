"""The cost figure: what accuracy costs in time (docs/figures.md, "The cost figure").

One panel per observable (``p``, ``v/w``, ``W``, ``T``, ``X``, ``R``): the
error against the CPU time of the run's production strain, log-log, one
series per setting of the cost–accuracy study (``analysis.cost``), each point
labelled by its value. The error is in units of the statistical error of a
standard run of the scale (the dashed line at 1): for the systematic series
(time step for each integrator, solver tolerance, ``N``; filled markers, solid
lines) it is ``|x - x_ref|`` with the combined statistical error as error bar,
an open marker where the deviation is within that error (consistent with
zero); for the statistical series (production strain; open markers, dashed)
it is the run's own statistical error, and (small markers, dotted) its
deviation from the reference, of which these runs are the first part. The star is the reference run's own
statistical error. Unstable runs are listed on the figure.

``draw(table)`` takes the table ``cost.csv`` as a ``pandas.DataFrame``.
"""
import math

import numpy as np

from .common import LABELS, PAGE_WIDTH, no_data, panels

OBSERVABLES = ("p", "v_over_w", "W", "frac_T", "frac_X", "frac_R")
STYLE = {
    "dt-heun": dict(color="C0", marker="o", ls="-", label=r"$\Delta t$, Heun"),
    "dt-verlet": dict(color="C1", marker="s", ls="-", label=r"$\Delta t$, Verlet"),
    "tolerance": dict(color="C2", marker="^", ls="-", label="solver tolerance"),
    "N": dict(color="C3", marker="D", ls="-", label=r"$N$"),
    "strain": dict(color="C4", marker="v", ls="--", label="strain (statistical)"),
}


def _value_label(series, value):
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value)
    if series == "tolerance":
        mantissa, exponent = f"{value:.0e}".split("e")
        return rf"$10^{{{int(exponent)}}}$" if mantissa == "1" else f"{value:.0e}"
    if series == "N":
        return f"{int(value)}"
    return f"{value:g}"


def draw(table):
    fig, axes = panels(len(OBSERVABLES), columns=3, width=PAGE_WIDTH, aspect=0.85)
    standard = table[table["kind"] == "threshold"]
    ok = table[table["status"] == "ok"]
    strain = float(standard["production_strain"].iloc[0]) if len(standard) else math.nan
    for ax, name in zip(axes, OBSERVABLES):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("production CPU time (s)")
        ax.set_ylabel(f"error of {LABELS.get(name, name)} / $\\sigma_\\mathrm{{std}}$")
        if f"{name}_ratio" not in table or not np.isfinite(
                table[f"{name}_ratio"].astype(float)).any():
            no_data(ax, name)
            continue
        sigma = float(standard[f"{name}_error"].iloc[0]) if len(standard) else math.nan
        drawn = False
        for series, style in STYLE.items():
            rows = ok[ok["series"] == series]
            x = rows["production_cpu_time"].astype(float).values
            y = rows[f"{name}_ratio"].astype(float).values
            keep = np.isfinite(x) & np.isfinite(y) & (y > 0)
            if not keep.any():
                continue
            rows, x, y = rows[keep], x[keep], y[keep]
            order = np.argsort(x)
            rows, x, y = rows.iloc[order], x[order], y[order]
            systematic = series != "strain"
            err = (rows[f"{name}_dev_err"].astype(float).values / sigma) if systematic \
                else None
            ax.plot(x, y, color=style["color"], ls=style["ls"], lw=0.8,
                    label=style["label"])
            if systematic:
                lower = np.minimum(err, 0.95 * y)
                ax.errorbar(x, y, yerr=[lower, err], ls="none", color=style["color"],
                            lw=0.6, alpha=0.45)
                resolved = y > err
                ax.plot(x[resolved], y[resolved], ls="none", marker=style["marker"],
                        color=style["color"])
                ax.plot(x[~resolved], y[~resolved], ls="none", marker=style["marker"],
                        color=style["color"], mfc="white")
            else:
                ax.plot(x, y, ls="none", marker=style["marker"], color=style["color"],
                        mfc="white")
                # the same runs' deviation from the reference (they are its first
                # part: transients and slow fluctuations of short runs show here)
                dev = np.abs(rows[f"{name}_dev"].astype(float).values) / sigma
                show = np.isfinite(dev) & (dev > 0)
                if show.any():
                    ax.plot(x[show], dev[show], ls=":", lw=0.8, marker=style["marker"],
                            ms=2.5, color=style["color"],
                            label=r"strain: $|x - x_\mathrm{ref}|$")
            for xi, yi, value in zip(x, y, rows["value"].values):
                ax.annotate(_value_label(series, value), (xi, yi), xytext=(2, 2),
                            textcoords="offset points", fontsize=5,
                            color=style["color"])
            drawn = True
        ref = ok[ok["series"] == "reference"]
        if len(ref):
            x = float(ref["production_cpu_time"].iloc[0])
            y = float(ref[f"{name}_ratio"].iloc[0])
            if np.isfinite(x) and np.isfinite(y) and y > 0:
                ax.plot([x], [y], ls="none", marker="*", ms=7, color="k",
                        label="reference (its statistical error)")
        ax.axhline(1.0, color="0.3", ls="--", lw=0.8,
                   label=rf"$\sigma_\mathrm{{std}}$: standard run, strain {strain:g}")
        ax.text(0.03, 0.03, rf"$\sigma_\mathrm{{std}} = {sigma:.2g}$",
                transform=ax.transAxes, fontsize=6, color="0.3")
        if not drawn:
            no_data(ax, f"no finite errors of {name}")
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=6.5,
                   frameon=False)
    unstable = table[table["status"] == "unstable"]
    if len(unstable):
        fig.suptitle("unstable (engine stopped): " + ", ".join(
            f"{s} {_value_label(s, v)}" for s, v in zip(unstable["series"],
                                                         unstable["value"])),
            fontsize=7, color="C3")
    return fig
