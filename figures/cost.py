"""The cost figure: what accuracy costs in time (docs/figures.md, "The cost figure").

One panel per observable (``p``, ``v/w``, ``W``, ``T``, ``X``, ``R``): the
error against the CPU time of the run's production strain, log-log, one
marker and colour per series of the cost–accuracy study (``analysis.cost``),
explained once in the figure's legend. The error is in units of the
statistical error ``sigma_std`` of a standard run of the scale; the shaded
band below the dashed line at 1 is "within the error". For the systematic
series (time step for each integrator, solver tolerance, ``N``) it is
``|x - x_ref|`` (means of the replicas) with twice the combined statistical
error as a faint error bar, the interval of the verdict (``analysis.cost.
verdict``): a filled marker where the verdict is decided (within: the bar
stays at or below 1; outside: it stays above), an open one where it is
unresolved (the bar straddles 1); for the statistical series (production strain; open
markers, dashed) it is the run's own statistical error, and (small markers,
dotted) its deviation from the reference, of which these runs are the first
part. The star is the reference run's own statistical error.

The **front** (black staircase) joins the settings that are cheapest for
their error: the stable runs of the systematic series and the reference (all
of the reference's production strain, so their CPU times compare settings)
that no other such run beats in both CPU time and error; the staircase reads
"the least CPU time for an error up to this". The strain series is not on it:
it varies how long a run is, not a setting. The scale's current defaults
(the table's ``default`` column) are ringed. Only the front and the defaults
are labelled with their value, each label where it covers no other text
(``place_labels``); a label with no free place is left out. Unstable runs
are listed above the panels.

``draw(table)`` takes the table ``cost.csv`` as a ``pandas.DataFrame``.
"""
import math

import numpy as np

import matplotlib.ticker as mticker

from .common import LABELS, PAGE_WIDTH, no_data, panels, place_labels, tidy_log_axes

OBSERVABLES = ("p", "v_over_w", "W", "frac_T", "frac_X", "frac_R")
STYLE = {
    "dt-heun": dict(color="C0", marker="o", ls="-", label=r"$\Delta t$, Heun"),
    "dt-verlet": dict(color="C1", marker="s", ls="-", label=r"$\Delta t$, Verlet"),
    "tolerance": dict(color="C2", marker="^", ls="-", label="solver tolerance"),
    "N": dict(color="C3", marker="D", ls="-", label=r"$N$"),
    "strain": dict(color="C4", marker="v", ls="--", label="strain (statistical)"),
}
REFERENCE_LABEL = "reference (its statistical error)"
FRONT_LABEL = "front: cheapest for its error"
DEFAULT_LABEL = "current default"
UNRESOLVED_LABEL = r"open: unresolved ($\pm 2$ errors straddle $\sigma_\mathrm{std}$)"
WITHIN_LABEL = r"within the error ($\leq\sigma_\mathrm{std}$)"
#: The verdict's interval: this many errors of the deviation (as analysis.cost).
VERDICT_ERRORS = 2.0
X_LABEL = "production CPU time (s)"


def _value_label(series, value):
    if series == "reference":
        return "ref"
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value)
    if series == "tolerance":
        mantissa, exponent = f"{value:.0e}".split("e")
        return rf"$10^{{{int(exponent)}}}$" if mantissa == "1" else f"{value:.0e}"
    if series == "N":
        return f"N={int(value)}"
    return f"{value:g}"


def _decided(rows, name, y, err):
    """Where an observable's verdict is within or outside (the table's
    ``<name>_verdict``); for a table without verdicts, where the interval
    ``y +- err`` does not straddle 1."""
    column = f"{name}_verdict"
    if column in rows:
        return rows[column].isin(["within", "outside"]).values
    return (y + err <= 1.0) | (y - err > 1.0)


def _points(rows, name):
    """CPU time, error ratio and the rows themselves, where both are finite
    and the error is > 0 (a log axis), sorted by CPU time."""
    x = rows["production_cpu_time"].astype(float).values
    y = rows[f"{name}_ratio"].astype(float).values
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    order = np.argsort(x[keep], kind="stable")
    return x[keep][order], y[keep][order], rows[keep].iloc[order]


def front(x, y):
    """Indices of the Pareto front of points ``(x, y)``: those that no other
    point beats in both (less or equal in both, less in one), by increasing
    ``x``."""
    order = np.lexsort((y, x))
    chosen, best = [], math.inf
    for k in order:
        if y[k] < best:
            chosen.append(int(k))
            best = y[k]
    return chosen


def _panel(ax, table, name, sigma):
    """Draw one observable; returns the points to label, ``(x, y, text,
    color)``, defaults first, then the front by increasing CPU time."""
    ok = table[table["status"] == "ok"]
    unresolved = False
    for series, style in STYLE.items():
        x, y, rows = _points(ok[ok["series"] == series], name)
        if not len(x):
            continue
        color, marker = style["color"], style["marker"]
        ax.plot(x, y, color=color, ls=style["ls"], lw=0.6, alpha=0.6)
        if series != "strain":
            err = VERDICT_ERRORS * rows[f"{name}_dev_err"].astype(float).values / sigma
            ax.errorbar(x, y, yerr=[np.minimum(err, 0.95 * y), err], ls="none",
                        color=color, lw=0.5, alpha=0.3)
            resolved = _decided(rows, name, y, err)
            ax.plot(x[resolved], y[resolved], ls="none", marker=marker, color=color,
                    label=style["label"])
            ax.plot(x[~resolved], y[~resolved], ls="none", marker=marker, color=color,
                    mfc="white", label=None if resolved.any() else style["label"])
            unresolved = unresolved or bool((~resolved).any())
        else:
            ax.plot(x, y, ls="none", marker=marker, color=color, mfc="white",
                    label=style["label"])
            # the same runs' deviation from the reference (they are its first
            # part: transients and slow fluctuations of short runs show here)
            dev = np.abs(rows[f"{name}_dev"].astype(float).values) / sigma
            show = np.isfinite(dev) & (dev > 0)
            if show.any():
                ax.plot(x[show], dev[show], ls=":", lw=0.6, marker=marker, ms=2,
                        color=color, alpha=0.6, label=r"strain: $|x - x_\mathrm{ref}|$")
    if unresolved:
        ax.plot([], [], ls="none", marker="o", color="0.4", mfc="white",
                label=UNRESOLVED_LABEL)
    x, y, rows = _points(ok[ok["series"] == "reference"], name)
    if len(x):
        ax.plot(x[:1], y[:1], ls="none", marker="*", ms=7, color="k",
                label=REFERENCE_LABEL)
    labels = []
    if "default" in table:
        x, y, rows = _points(ok[ok["default"].astype(bool)], name)
        if len(x):
            ax.plot(x, y, ls="none", marker="o", ms=8, mfc="none", mec="k", mew=0.9,
                    gid="default", label=DEFAULT_LABEL, zorder=4)
            labels += [(xi, yi, _value_label(s, v), STYLE[s]["color"])
                       for xi, yi, s, v in zip(x, y, rows["series"], rows["value"])]
    settings = ok[ok["kind"].isin(["systematic", "reference"])]
    x, y, rows = _points(settings, name)
    if len(x):
        on = front(x, y)
        fx, fy = x[on], y[on]
        # the staircase as explicit corners, so that its segments count as data
        # where the labels look for room
        sx = np.repeat(fx, 2)[1:]
        sy = np.repeat(fy, 2)[:-1]
        ax.plot(sx, sy, color="k", lw=1.1, alpha=0.8, zorder=1.5, gid="front",
                label=FRONT_LABEL)
        done = {(xi, yi) for xi, yi, _, _ in labels}
        labels += [(xi, yi, _value_label(s, v), STYLE.get(s, {"color": "k"})["color"])
                   for xi, yi, s, v in zip(fx, fy, rows["series"].values[on],
                                           rows["value"].values[on])
                   if (xi, yi) not in done]
    return labels


def _whole_decades(ax):
    """The CPU-time axis from one power of ten to another, at least two
    decades: labels at the powers of ten only (a narrow panel has no room for
    the minor ones)."""
    lo, hi = ax.get_xlim()
    if not (lo > 0 and hi > lo):
        return
    lo, hi = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
    hi = max(hi, lo + 2)
    ax.set_xlim(10.0 ** lo, 10.0 ** hi)
    ax.xaxis.set_minor_formatter(mticker.NullFormatter())


def draw(table):
    fig, axes = panels(len(OBSERVABLES), columns=3, width=PAGE_WIDTH, aspect=0.85)
    standard = table[table["kind"] == "threshold"]
    strain = float(standard["production_strain"].iloc[0]) if len(standard) else math.nan
    to_label = {}
    for ax, name in zip(axes, OBSERVABLES):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(X_LABEL)
        ax.set_ylabel(f"error of {LABELS.get(name, name)} / $\\sigma_\\mathrm{{std}}$")
        if f"{name}_ratio" not in table or not np.isfinite(
                table[f"{name}_ratio"].astype(float)).any():
            no_data(ax, name)
            continue
        sigma = float(standard[f"{name}_error"].iloc[0]) if len(standard) else math.nan
        ax.set_title(rf"$\sigma_\mathrm{{std}} = {sigma:.2g}$", loc="right", fontsize=6,
                     pad=3, color="0.3")
        to_label[name] = _panel(ax, table, name, sigma)
        ax.axhline(1.0, color="0.3", ls="--", lw=0.8,
                   label=rf"$\sigma_\mathrm{{std}}$: standard run, strain {strain:g}")
        if not ax.lines[:-1]:
            no_data(ax, f"no finite errors of {name}")
            continue
        _whole_decades(ax)
        lo, hi = ax.get_ylim()
        ax.axhspan(min(lo, 1e-3), 1.0, color="C2", alpha=0.08, lw=0, label=WITHIN_LABEL)
        ax.set_ylim(lo, hi)
    handles, labels = {}, []
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            if label not in handles:
                handles[label] = handle
                labels.append(label)
    if labels:
        fig.legend([handles[k] for k in labels], labels, loc="outside lower center",
                   ncol=4, fontsize=6.5, frameon=False)
    unstable = table[table["status"] == "unstable"]
    if len(unstable):
        defaults = unstable["default"].astype(bool).values if "default" in unstable \
            else np.zeros(len(unstable), dtype=bool)
        fig.suptitle("unstable (engine stopped): " + ", ".join(
            f"{s} {_value_label(s, v)}" + (" (the current default)" if d else "")
            for s, v, d in zip(unstable["series"], unstable["value"], defaults)),
            fontsize=7, color="C3")
    # labels last, on the final layout (tick labels included)
    tidy_log_axes(fig)
    fig.draw_without_rendering()
    taken = []
    for ax, name in zip(axes, OBSERVABLES):
        for label in place_labels(ax, to_label.get(name, []), taken):
            label.set_gid("label")
    return fig
