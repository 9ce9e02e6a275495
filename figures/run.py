"""A look at one run: its time series against strain (``python -m figures run``).

One panel per quantity (default ``p``, ``sigma``, ``v_over_w``, ``z``): the
instantaneous value of every sample against the accumulated strain; the run's
summary value with its statistical error as a horizontal line with a band,
its value printed on the panel; the warm-up, which the run discards and does
not sample, as a grey span from the run's start strain to the start of the
production window. The title gives the scene, the code version, the steps
and the wall time.

The run file (``engine/output.py``) holds the raw sums each sample measured
(``p_series``, ``v2_series``, ``contacts_series``, ...), not the summary
quantities themselves, so each quantity here is a function of those series
(``analysis.observables.QUANTITIES``), the same function
``engine.measure.summarise`` applies to
their time averages. A sample's point is that function of the sample; the
summary line is the function of the averages, which for a ratio (``v/w``,
``W``, the fractions) need not be the mean of the plotted points.

``draw(ds)`` takes the run file as an ``xarray.Dataset`` (``read`` opens and
checks one) and returns the figure. This module reads a single run file, not
the aggregated datasets of the figure modules. Usage: docs/run-viewer.md;
tests: tests/test_run_viewer.py.
"""
import math
from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from analysis.observables import QUANTITIES, available, scene_of

from .common import LABELS, PAGE_WIDTH, panels, rate_label

DEFAULT_SERIES = ("p", "sigma", "v_over_w", "z")

#: Labels of quantities the shared LABELS lack, or whose shared label means
#: something else (fig6 plots the negative of wz_over_gammadot).
RUN_LABELS = {
    "sigma": r"$\sigma$",
    "power_in": r"$\sigma\dot\gamma V$",
    "v": r"$v$",
    "w": r"$\omega$",
    "wz_over_gammadot": r"$\omega_z/\dot\gamma$",
    "z": r"$z$",
    "power_dissipated": r"$P_\mathrm{dis}$",
    "power_balance": r"$\sigma\dot\gamma V - P_\mathrm{dis}$",
    "elastic_energy": r"$E_\mathrm{el}/N$",
    "kinetic_energy": r"$E_\mathrm{kin}/N$",
}
WARMUP_LABEL = "warm-up (discarded)"
SAMPLES_LABEL = "samples"
MEAN_LABEL = "run mean ± error"
SAMPLE_COLOR = "C0"
MEAN_COLOR = "C3"
WARMUP_COLOR = "0.85"
#: Height of a line of the printed value, as a fraction of a panel's height.
TEXT_LINE_FRACTION = 0.14


class RunViewError(ValueError):
    """A run file cannot be viewed as asked (one-line message)."""


def label(name):
    return RUN_LABELS.get(name, LABELS.get(name, name))


def is_run(ds):
    """Whether ``ds`` looks like a run file: time series along ``strain``
    and the run's strain attributes."""
    return ("strain" in ds.dims and any(v.endswith("_series") for v in ds.data_vars)
            and "warmup_strain" in ds.attrs)


def read(path):
    """The run file at ``path`` as a loaded ``xarray.Dataset``; raises
    ``RunViewError`` (one line) for a missing or unreadable file or a file
    that is not a run. The errors are those the analysis uses, recomputed
    from the series (``analysis.aggregate.reestimated``, docs/errors.md)."""
    from analysis.aggregate import SOURCE_FILE, AggregationError, open_dataset, reestimated

    try:
        ds = open_dataset(path, what="run file")
    except AggregationError as error:
        raise RunViewError(str(error)) from None
    if not is_run(ds):
        hint = (" (it is a set of runs such as runs.nc)"
                if SOURCE_FILE in ds.data_vars else "")
        raise RunViewError(f"{path} is not a run file of python -m engine run: no time "
                           f"series along strain{hint}")
    return reestimated(ds)


def sample_values(ds, name):
    """The instantaneous ``name`` of every sample (along ``strain``)."""
    needs, function = QUANTITIES[name]
    g, n = scene_of(ds)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(function({k: ds[f"{k}_series"].values for k in needs}, g, n),
                          dtype=float)


def value_of_averages(ds, name):
    """``name`` as a function of the time-averaged series: the run's summary
    value (``engine.measure.summarise``) recomputed from its series."""
    needs, function = QUANTITIES[name]
    g, n = scene_of(ds)
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(function({k: ds[f"{k}_series"].values.mean(axis=0) for k in needs},
                              g, n))


def check_series(ds, names):
    """Refuse (one line) a name that is not a quantity or that the run lacks."""
    have = available(ds)
    for name in names:
        if name not in QUANTITIES:
            raise RunViewError(f"unknown series {name!r}: choose from "
                               f"{', '.join(QUANTITIES)} or all")
        if name not in have:
            needs = ", ".join(f"{k}_series" for k in QUANTITIES[name][0]
                              if f"{k}_series" not in ds)
            why = "; W needs spheroids" if name == "W" else ""
            raise RunViewError(f"this run has no {name}: it needs {needs} (measured "
                               f"groups: {ds.attrs.get('measure', '?')}{why})")


def resolve_series(ds, names):
    """The quantities to draw: ``names`` (``all``: every one the run holds;
    empty: the defaults the run holds)."""
    if not names:
        names = [n for n in DEFAULT_SERIES if n in available(ds)]
        if not names:
            raise RunViewError(f"this run holds none of {', '.join(DEFAULT_SERIES)} "
                               f"(measured groups: {ds.attrs.get('measure', '?')}): "
                               f"name them with --series")
        return names
    if "all" in names:
        return available(ds)
    check_series(ds, names)
    return list(dict.fromkeys(names))


def strain_window(ds):
    """``(start, production_start, end)`` strains of the run."""
    start = float(ds.attrs.get("start_strain", 0.0))
    production = float(ds.attrs.get("production_start_strain",
                                    start + float(ds.attrs["warmup_strain"])))
    end = float(ds.attrs.get("end_strain", ds["strain"].values[-1]))
    return start, production, end


def value_text(value, error):
    """``value ± error`` rounded at the error's second significant digit."""
    if not math.isfinite(value):
        return "not finite"
    if not (math.isfinite(error) and error > 0):
        return f"{value:.4g} (no error)"
    decimals = 1 - math.floor(math.log10(error))
    if 0 <= decimals <= 6 and abs(value) < 1e6:
        return f"{value:.{decimals}f} ± {error:.{decimals}f}"
    return f"{value:.3g} ± {error:.2g}"


def _mu_text(mu):
    return r"\infty" if math.isinf(mu) else f"{mu:g}"


def title(ds, source=None):
    a = ds.attrs
    scene = (rf"$\alpha={float(a['alpha']):g}$, $\phi={float(a['phi']):g}$, "
             rf"{rate_label(float(a['gammadot']))}, $\mu={_mu_text(float(a['mu']))}$, "
             rf"$N={int(a['N'])}$, seed {a.get('seed', '?')}")
    wall = float(a.get("wall_time", math.nan))
    cost = (f"code {a.get('code_version', '?')}, {int(a.get('steps', 0))} steps, "
            f"wall time {wall:.3g} s" + (" (resumed)" if int(a.get("resumed", 0)) else ""))
    return "\n".join(([Path(source).name] if source else []) + [scene, cost])


def _print_value(ax, text, values):
    """Print ``text`` at the top left of the panel, above the data: the y
    range is raised so that ``values`` stay in the part of the panel below
    the text. (A series across the whole strain axis leaves no free corner,
    and searching for one redraws the figure per try, which is slow with
    many panels.)"""
    values = np.concatenate([np.ravel(v) for v in values])
    values = values[np.isfinite(values)]
    if values.size:
        lo, hi = values.min(), values.max()
        span = hi - lo if hi > lo else max(abs(hi), 1.0) * 1e-3
        lo, hi = lo - 0.05 * span, hi + 0.05 * span
        free = TEXT_LINE_FRACTION * (text.count("\n") + 1) + 0.04
        ax.set_ylim(lo, lo + (hi - lo) / (1.0 - free))
    ax.text(0.02, 0.96, text, transform=ax.transAxes, ha="left", va="top", fontsize=7)


def _key(warmup):
    """Handles and labels of the figure's key."""
    handles = [Line2D([], [], color=SAMPLE_COLOR, lw=0.7),
               (Patch(color=MEAN_COLOR, alpha=0.25, lw=0),
                Line2D([], [], color=MEAN_COLOR, lw=0.9))]
    labels = [SAMPLES_LABEL, MEAN_LABEL]
    if warmup:
        handles.append(Patch(color=WARMUP_COLOR, lw=0))
        labels.append(WARMUP_LABEL)
    return handles, labels


def draw(ds, series=(), source=None):
    """The figure of run ``ds``: one panel per quantity of ``series``
    (``resolve_series``), the title naming ``source`` when given."""
    names = resolve_series(ds, list(series))
    start, production, end = strain_window(ds)
    strain = ds["strain"].values
    columns = 1 if len(names) == 1 else 2 if len(names) <= 4 else 3
    fig, axes = panels(len(names), columns=columns, width=PAGE_WIDTH, aspect=0.6)
    for ax, name in zip(axes, names):
        ax.plot(strain, sample_values(ds, name), color=SAMPLE_COLOR, lw=0.7,
                label=SAMPLES_LABEL)
        if production > start:
            ax.axvspan(start, production, color=WARMUP_COLOR, lw=0, zorder=0,
                       label=WARMUP_LABEL)
        value = float(ds[name].values) if name in ds else math.nan
        error = float(ds[f"{name}_err"].values) if f"{name}_err" in ds else math.nan
        if math.isfinite(value):  # over the production window it averages
            ax.plot([production, end], [value, value], color=MEAN_COLOR, lw=0.9,
                    label=MEAN_LABEL)
            if math.isfinite(error):
                ax.fill_between([production, end], value - error, value + error,
                                color=MEAN_COLOR, alpha=0.25, lw=0)
        reliable = int(ds[name].attrs.get("error_reliable", 1)) if name in ds else 1
        _print_value(ax, f"{label(name)} = {value_text(value, error)}"
                     + ("" if reliable else "\n(series short: error unreliable)"),
                     [sample_values(ds, name), [value - error, value + error]])
        ax.set_xlim(start, max(end, strain[-1]))
        ax.set_xlabel(r"strain $\dot\gamma t$")
        ax.set_ylabel(label(name))
    fig.legend(*_key(production > start), loc="outside lower center", ncol=3,
               frameon=False)
    fig.suptitle(title(ds, source), fontsize=8)
    return fig
