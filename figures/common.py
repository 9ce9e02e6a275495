"""What every figure shares: loading the datasets, one visual language.

A figure module has one function, ``draw(data) -> matplotlib Figure``, where
``data`` is a ``FigureData``: the aggregated runs, their extrapolations and
the jamming densities, read by ``analysis.datasets`` (the reader of the
comparison too: a point by scene, phi_J, a fit with its curve and its
rates). Figures only read these datasets.

Visual language: shear rates coloured from low (dark) to high (light) on one
log-scaled colour map in every figure; one marker per aspect ratio, the same
in every figure (spheres open circles, alpha = 1.02 squares, ...); dashed
vertical lines at phi_J; panel letters (a), (b), ... above the axes (clear of
the data); legends and printed values placed clear of the data; log axes that
span less than a decade labelled in plain numbers; widths for a two-column
paper; vector PDF plus PNG. Curves that are one per aspect ratio (not per
rate) take ``alpha_color``. Extrapolated values claim no more than the
comparison does: drawn (filled, with error bars) or printed only where the
fit is usable (converged, inside the quantity's physical range, an error
narrower than it: ``analysis.datasets.Fit.problem``), always with the rates
of the fit, and marked as not the study's gammadot -> 0 value where the
comparison's gate (the study file's ``needs``) says the regime is not
reached; where no fit is usable, the value at the lowest rate reached is
drawn open and labelled so, and fit curves are dotted. Tick labels carry no
offset. The
study's published values (analysis/study.yaml) are grey stars labelled
"study" (``study_mark``), on the left edge of a rate axis for a value at
gammadot -> 0. A panel whose data the scale did not produce says so instead
of failing.
"""
import functools
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker as mticker  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from analysis.datasets import Datasets, load, rate_range  # noqa: E402,F401

from . import spec  # noqa: E402

COLUMN_WIDTH = 3.4  # inches, one column of a two-column paper
PAGE_WIDTH = 7.0
RATE_CMAP = "viridis"
MARKERS = ["o", "s", "^", "v", "D", "<", ">", "p", "h", "*", "X", "P"]
SPHERE_MARKERSIZE = 7  # "big open circles" where spheres are the reference

LABELS = {
    "gammadot": r"$\dot\gamma$",
    "phi": r"$\phi$",
    "alpha": r"$\alpha$",
    "eta": r"$\sigma/\dot\gamma$",
    "p": r"$p$",
    "v_over_w": r"$v/\omega$",
    "W": r"$W$",
    "frac_T": r"$T/\langle v_C^2\rangle$",
    "frac_X": r"$X/\langle v_C^2\rangle$",
    "frac_R": r"$R/\langle v_C^2\rangle$",
    "gRT": r"$g_{RT}$",
    "vC_over_gammadot": r"$v_C/\dot\gamma$",
    "wz_over_gammadot": r"$-\omega_z/\dot\gamma$",
    "v_over_gammadot": r"$v/\dot\gamma$",
    "w_over_gammadot": r"$\omega/\dot\gamma$",
    "phi_J": r"$\phi_J$",
}

#: Labels of values extrapolated to gammadot -> 0 (docs/figures.md, figs 3c, 6),
#: by quantity; which quantities are extrapolated is analysis.fits.EXTRAPOLATED.
LABELS_0 = {
    "W": r"$W_0$",
    "v_over_w": r"$[v/\omega]_0$",
    "frac_T": r"$T_0$",
    "frac_X": r"$X_0$",
    "frac_R": r"$R_0$",
    "wz_over_gammadot": r"$-[\omega_z/\dot\gamma]_0$",
    "p": r"$p_0$",
}
NO_DATA = "no data at this scale"

plt.rcParams.update({
    "axes.formatter.useoffset": False,  # plain tick labels, never "+2.25" offsets
    "font.size": 8, "axes.labelsize": 9, "legend.fontsize": 6.5,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.markersize": 3.5,
    "errorbar.capsize": 1.5, "savefig.dpi": 200, "figure.dpi": 100,
})


#: The three datasets a figure reads (analysis.datasets, the reader the
#: comparison uses too): ``runs``, ``extrapolations``, ``phi_J``; ``rates``,
#: ``select``, ``phi_J_of``, ``fit``.
FigureData = Datasets


def rate_color(gammadot, rates):
    """Colour of a shear rate on the shared log-scaled map."""
    rates = np.asarray(rates, dtype=float)
    lo, hi = np.log10(rates.min()), np.log10(rates.max())
    t = 0.5 if hi == lo else (np.log10(gammadot) - lo) / (hi - lo)
    return plt.get_cmap(RATE_CMAP)(0.05 + 0.85 * t)


def _index(alpha, alphas):
    alphas = sorted(float(a) for a in alphas)
    hits = [k for k, a in enumerate(alphas) if abs(a - float(alpha)) < 1e-9]
    return hits[0] if hits else 0


def is_sphere(alpha):
    return abs(float(alpha) - 1.0) < 1e-9


def alpha_marker(alpha, alphas=()):
    """Marker of an aspect ratio, the same in every figure: circles for the
    spheres, then one per alpha > 1 by its rank among the ellipsoids of
    ``alphas`` (1.02, the smallest studied, gets squares)."""
    if is_sphere(alpha):
        return MARKERS[0]
    ellipsoids = [a for a in alphas if not is_sphere(a)]
    return MARKERS[1 + _index(alpha, ellipsoids) % (len(MARKERS) - 1)]


def alpha_style(alpha, alphas=(), big_spheres=False):
    """Marker keywords of an aspect ratio: spheres open (big if asked)."""
    style = {"marker": alpha_marker(alpha, alphas)}
    if is_sphere(alpha):
        style["mfc"] = "none"
        if big_spheres:
            style["ms"] = SPHERE_MARKERSIZE
    return style


def alpha_color(alpha, alphas):
    """Colour of an aspect ratio where curves are one per alpha (not per rate)."""
    return f"C{_index(alpha, alphas) % 10}"


def alpha_label(alpha):
    return rf"$\alpha={alpha:.2f}$" + (" (spheres)" if is_sphere(alpha) else "")


def rate_label(gammadot):
    mantissa, exponent = f"{gammadot:.0e}".split("e")
    return rf"$\dot\gamma={mantissa}\times10^{{{int(exponent)}}}$" if mantissa != "1" \
        else rf"$\dot\gamma=10^{{{int(exponent)}}}$"


def key_handles(data, rates, alphas):
    """Legend handles of the visual language itself: one coloured line per
    shear rate of ``rates`` (coloured among all of ``data``), one black marker
    per aspect ratio."""
    handles = [Line2D([], [], color=rate_color(g, data.rates), lw=1.2, label=rate_label(g))
               for g in rates]
    handles += [Line2D([], [], color="k", ls="none", label=alpha_label(a),
                       **alpha_style(a, alphas)) for a in alphas]
    return handles


def panels(count, columns=None, width=PAGE_WIDTH, aspect=0.8):
    columns = columns or count
    rows = math.ceil(count / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(width, width / columns * aspect * rows),
                             squeeze=False, constrained_layout=True)
    axes = axes.ravel()
    for ax in axes[count:]:
        ax.set_visible(False)
    for k, ax in enumerate(axes[:count]):
        if count > 1:  # the letter sits above the axes, clear of the data
            ax.set_title(f"({chr(ord('a') + k)})", loc="left", fontweight="bold",
                         fontsize=9, pad=3)
    return fig, list(axes[:count])


def no_data(ax, what):
    """Mark a panel whose data this scale did not produce."""
    ax.text(0.5, 0.5, f"{NO_DATA}:\n{what}", transform=ax.transAxes,
            ha="center", va="center", color="0.4", fontsize=7)


def has(ds, name):
    return name in ds and ds.sizes.get("run", 1) > 0 and np.isfinite(ds[name].values).any()


def errorbar(ax, x, ds, name, scale=None, **style):
    """``ds[name]`` with its error bars against ``x``; ``scale`` multiplies
    both (e.g. ``-1/gammadot``). Points whose error is flagged unreliable
    (``<name>_reliable`` 0, docs/errors.md) are drawn again on top with an
    open (white) marker of the same colour, outside the legend."""
    y = np.asarray(ds[name].values, dtype=float)
    err = np.asarray(ds[f"{name}_err"].values, dtype=float) if f"{name}_err" in ds \
        else None
    if scale is not None:
        y = y * scale
        err = None if err is None else err * np.abs(scale)
    drawn = ax.errorbar(x, y, yerr=err, **style)
    flag = f"{name}_reliable"
    if flag in ds and style.get("marker", plt.rcParams["lines.marker"]) not in (None, "", "none"):
        open_ = np.asarray(ds[flag].values, dtype=float) < 0.5
        open_ &= np.isfinite(y)
        if open_.any():
            ax.plot(np.asarray(x, dtype=float)[open_], y[open_], ls="none",
                    marker=style.get("marker", plt.rcParams["lines.marker"]),
                    ms=style.get("ms", style.get("markersize", plt.rcParams["lines.markersize"])),
                    mfc="white", mec=drawn.lines[0].get_color(), label="_nolegend_",
                    zorder=drawn.lines[0].get_zorder() + 0.1)
    return drawn


def plot_against_phi(ax, data, name, alpha, rates, mu=math.inf, phi_min=0.0,
                     scale_by_rate=False, labelled=True, **style):
    """One curve of ``name`` against phi for each shear rate (coloured on the
    shared rate map, labelled by rate unless ``labelled`` is false, marked as
    ``alpha`` unless ``style`` says otherwise); returns whether anything was
    drawn. A rate run at a single density only (a rate of the phi_J ladder
    that the density sweep does not have) is no curve against phi and is
    left out."""
    ax.set_xlabel(LABELS["phi"])
    ax.set_ylabel(LABELS.get(name, name))
    drawn = False
    for g in rates:
        sel = data.select(alpha=alpha, gammadot=g, mu=mu)
        sel = sel.isel(run=np.flatnonzero(sel["phi"].values >= phi_min - 1e-12))
        if not has(sel, name) or len(set(np.round(sel["phi"].values, 6))) < 2:
            continue
        sel = sel.sortby("phi")
        errorbar(ax, sel["phi"].values, sel, name, scale=(1 / g if scale_by_rate else None),
                 color=rate_color(g, data.rates),
                 label=rate_label(g) if labelled else None, **{**alpha_style(alpha), **style})
        drawn = True
    return drawn


def phi_J_line(ax, data, alpha, x=None):
    """Dashed vertical line at phi_J(alpha) (or at ``x``)."""
    x = data.phi_J_of(alpha) if x is None else x
    if x is not None:
        ax.axvline(x, color="0.3", ls="--", lw=0.8)


STUDY_STYLE = {"marker": "*", "ms": 9, "mec": "k", "mew": 0.5, "ls": "none", "zorder": 5}
STUDY_COLOR = "0.6"


@functools.lru_cache(maxsize=1)
def _study():
    from analysis.study import load

    return load()


def study_value(row_id, variable):
    """The study's published value of ``variable`` in row ``row_id`` of
    analysis/study.yaml, in the dataset variable's sign (S7's ``-gRT0 =
    0.045`` is ``-0.045`` for ``gRT``)."""
    return _study().value(row_id, variable)


def study_last(handles, labels):
    """Legend entries with the study's references moved to the end."""
    order = sorted(range(len(labels)), key=lambda k: labels[k].startswith("study"))
    return [handles[k] for k in order], [labels[k] for k in order]


def study_mark(ax, y, x=None, label="study", color=STUDY_COLOR):
    """The study's published value as a star with a black edge, labelled
    ``label`` (which starts with "study"): at ``(x, y)``, or, with ``x``
    None, on the left edge of the panel (the gammadot -> 0 end of a rate
    axis). A y range already fixed is widened to show it."""
    if not ax.get_autoscaley_on():
        lo, hi = ax.get_ylim()
        if not lo <= y <= hi:
            pad = 0.05 * (max(hi, y) - min(lo, y))
            ax.set_ylim(min(lo, y - pad), max(hi, y + pad))
    if x is None:
        return ax.plot([0.0], [y], transform=ax.get_yaxis_transform(), clip_on=False,
                       color=color, label=label, **STUDY_STYLE)[0]
    return ax.plot([x], [y], color=color, label=label, **STUDY_STYLE)[0]


def plot_spheres_reference(ax, data, name, phi_min):
    """The spheres at their reference rate (spec.SPHERES_REFERENCE_RATE or
    the nearest run) as big open black circles against phi >= phi_min;
    returns whether anything was drawn."""
    rates = data.rates
    if not rates.size:
        return False
    reference = spec.nearest_rate(rates, spec.SPHERES_REFERENCE_RATE)
    spheres = data.select(alpha=spec.SPHERE_ALPHA, gammadot=reference).sortby("phi")
    spheres = spheres.isel(run=np.flatnonzero(spheres["phi"].values >= phi_min - 1e-12))
    if not has(spheres, name):
        return False
    errorbar(ax, spheres["phi"].values, spheres, name, color="k", ls="none",
             label="spheres, " + rate_label(reference), **alpha_style(1.0, big_spheres=True))
    return True


def plot_against_rate(ax, data, name, alpha, phi, scale=None, N=None, **style):
    """``name`` against gammadot at one (alpha, phi); ``scale`` is a function
    of the rates giving the factor (e.g. ``lambda g: 1/g``)."""
    kw = {} if N is None else {"N": N}
    ax.set_xscale("log")
    ax.set_xlabel(LABELS["gammadot"])
    ax.set_ylabel(LABELS.get(name, name))
    if phi is None:
        return False
    sel = data.select(alpha=alpha, phi=phi, **kw)
    if not has(sel, name):
        return False
    sel = sel.isel(run=np.flatnonzero(np.isfinite(sel[name].values)))
    g = sel["gammadot"].values
    errorbar(ax, g, sel, name, scale=None if scale is None else scale(g), **style)
    return True


def rate_curves(ax, data, name, alphas, phi_of=None, label=None, N=None, sign=1.0,
                per_rate=False, big_spheres=False, fits=False, **style):
    """``sign * name`` (divided by gammadot if ``per_rate``) against gammadot,
    one curve per aspect ratio in ``alphas`` (its colour and marker) at the
    density ``phi_of(alpha)`` (default phi_J(alpha)), labelled
    ``label(alpha, phi)``; with ``fits`` each with its fit Q0 + a gammadot^b.
    Returns the list of (alpha, fit or None) drawn."""
    phi_of = phi_of or data.phi_J_of
    every = sorted(set(float(a) for a in data.runs["alpha"].values) | set(alphas))
    drawn = []
    for alpha in alphas:
        phi = phi_of(alpha)
        color = alpha_color(alpha, every)
        text = None if label is None or phi is None else label(alpha, phi)
        if plot_against_rate(ax, data, name, alpha, phi, N=N,
                             scale=lambda g: sign / g if per_rate else sign * np.ones_like(g),
                             color=color, label=text,
                             **{**alpha_style(alpha, every, big_spheres), **style}):
            fit = fit_curve(ax, data, name, alpha, phi, N=N, sign=sign, color=color) \
                if fits else None
            drawn.append((alpha, fit))
    return drawn


def limit_check(row_id, variable=None):
    """The study's check behind a panel's gammadot -> 0 values (row
    ``row_id``: the one of ``variable``, else the first): its needs are the
    comparison's gate."""
    if variable is not None:
        return _study().check(row_id, variable)
    return _study().row(row_id).checks[0]


def not_the_limit(fits, check):
    """Why fits (usable ones) are not the study's gammadot -> 0 value by the
    comparison's gate (``check.unreached``): "" where they are."""
    facts = sorted({fact for fit in fits for fact in check.unreached(fit.rates)})
    return "; ".join(facts)


def fit_caption(fit, check, label, sign=1.0):
    """What a panel prints for one extrapolated value: the value with the
    rates of its fit, marked where the comparison's gate says it is not the
    study's gammadot -> 0 limit; or why there is none."""
    if fit is None:
        return rf"${label}$: no fit"
    if not fit.usable:
        reason = "did not converge" if not fit.converged else "not determined"
        return rf"${label}$: no usable fit ({reason})"
    text = (rf"${label} = {sign * fit.Q0:.3g}\pm{fit.Q0_err:.1g}$" + "\n" +
            rf"fit over $\dot\gamma$ = {rate_range(fit.rates)}")
    gate = not_the_limit([fit], check)
    if gate:
        text += "\n" + rf"not the study's $\dot\gamma\to0$ value" + "\n" + f"({gate})"
    return text


def fit_curve(ax, data, name, alpha, phi, N=None, sign=1.0, **style):
    """The fitted ``Q0 + a gammadot^b`` from the extrapolations, if any (solid
    where the fit is usable, dotted where not); returns the Fit or None."""
    fit = data.fit(name, alpha, phi, N=N)
    if fit is None:
        return None
    g = np.geomspace(data.rates.min() / 3, data.rates.max(), 100)
    ax.plot(g, sign * fit.curve(g), lw=0.8, ls="-" if fit.usable else ":", **style)
    return fit


def unusable_handle():
    """Legend entry for the dotted curves of fits that are not usable."""
    return Line2D([], [], color="0.3", ls=":", lw=0.8, label=UNUSABLE)


#: The legend's word for a fit that did not converge or is not determined.
UNUSABLE = "no usable fit"


def lowest_rate_value(data, name, alpha, phi, N=None):
    """``(value, error, gammadot)`` of ``name`` at the lowest rate run at
    (alpha, phi), or None."""
    if phi is None:
        return None
    sel = data.select(alpha=alpha, phi=phi, **({} if N is None else {"N": N}))
    if name not in sel:
        return None
    ok = np.flatnonzero(np.isfinite(sel[name].values))
    if not ok.size:
        return None
    k = int(ok[0])  # sorted by rate
    err = float(sel[f"{name}_err"].values[k]) if f"{name}_err" in sel else math.nan
    return float(sel[name].values[k]), err, float(sel["gammadot"].values[k])


def plot_limits(ax, data, name, alphas, sign=1.0, label=None, **style):
    """The gammadot -> 0 values of ``name`` at phi_J(alpha) against alpha:
    filled with error bars where the fit is usable; elsewhere the value at
    the lowest rate reached, open. Returns (the usable fits, the rates of
    the open points)."""
    color = style.pop("color", "k")
    marker = style.pop("marker", "o")
    usable, lowest = [], []
    for alpha in alphas:
        phi = data.phi_J_of(alpha)
        fit = data.fit(name, alpha, phi)
        if fit is not None and fit.usable:
            usable.append(fit)
            continue
        value = lowest_rate_value(data, name, alpha, phi)
        if value is not None:
            lowest.append((alpha, value))
    if usable:
        ax.errorbar([f.alpha for f in usable], [sign * f.Q0 for f in usable],
                    yerr=[f.Q0_err for f in usable], color=color, marker=marker, ls="-",
                    lw=0.8, label=label or LABELS_0.get(name, name), **style)
    if lowest:
        ax.errorbar([a for a, _ in lowest], [sign * v[0] for _, v in lowest],
                    yerr=[v[1] for _, v in lowest], color=color, marker=marker,
                    mfc="none", ls="none", **style)
    return usable, [v[2] for _, v in lowest]


def limits_caption(fits, check):
    """The note of a panel of gammadot -> 0 values: the rates the usable fits
    come from, and whether the comparison's gate ``check`` lets them stand
    for the study's gammadot -> 0 values ("" without fits)."""
    if not fits:
        return ""
    text = rf"fits over $\dot\gamma$ = {rate_range(g for f in fits for g in f.rates)}"
    gate = not_the_limit(fits, check)
    if gate:
        text += "\n" + rf"not the study's $\dot\gamma\to0$ values" + "\n" + f"({gate})"
    return text


def lowest_handle(rates):
    """Legend entry of the open points of ``plot_limits``."""
    return Line2D([], [], color="k", marker="o", mfc="none", ls="none",
                  label=rf"open: {UNUSABLE}, lowest $\dot\gamma$ {rate_range(rates)}")


def _data_points(ax):
    """Display coordinates of the data of a panel: the vertices of its data
    lines (densified along drawn segments) and of its error bars."""
    def display(xy):
        with np.errstate(all="ignore"):
            return ax.transData.transform(np.asarray(xy, dtype=float).reshape(-1, 2))

    points = []
    for line in ax.lines:
        if line.get_transform() is not ax.transData:  # axvline, axhline
            continue
        xy = display(line.get_xydata())
        if len(xy) > 1 and line.get_linestyle() not in ("None", "none", ""):
            t = np.linspace(0, 1, 12)[:, None, None]
            xy = (xy[:-1] + t * (xy[1:] - xy[:-1])).reshape(-1, 2)
        points.append(xy)
    for coll in ax.collections:
        if isinstance(coll, LineCollection):
            points += [display(seg) for seg in coll.get_segments()]
    xy = np.concatenate(points) if points else np.empty((0, 2))
    return xy[np.isfinite(xy).all(axis=1)]


def _covers(ax, artist):
    """How many data points of the panel lie under ``artist``."""
    ax.figure.draw_without_rendering()
    box = artist.get_window_extent().padded(2)
    xy = _data_points(ax)
    return int(((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) &
                (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)).sum())


def _raise_top(ax, bottom):
    """Raise the top of the y range so that the data end below ``bottom``
    (axes fraction)."""
    xy = _data_points(ax)
    if not xy.size:
        return
    top = ax.transAxes.inverted().transform(xy)[:, 1].max()
    lo, hi = ax.get_ylim()
    log = ax.get_yscale() == "log"
    f = np.log10 if log else (lambda v: v)
    lo_f, hi_f = f(lo), f(hi)
    data_top = lo_f + top * (hi_f - lo_f)
    new = lo_f + (data_top - lo_f) / max(bottom - 0.04, 0.3)
    if new > hi_f:
        ax.set_ylim(lo, 10 ** new if log else new)


def _fraction(ax, artist):
    """The extent of ``artist`` in axes fractions: (x0, y0), (x1, y1)."""
    ax.figure.draw_without_rendering()
    return ax.transAxes.inverted().transform(artist.get_window_extent())


def legend(ax, outside="right", **kw):
    """A legend inside the panel covering no data: where matplotlib finds
    room, else across the top (two columns where they fit) with the y range
    raised to make room, else outside the panel: to its ``right``, or
    ``below`` it (for panels side by side, which a legend at their right
    would squeeze)."""
    leg = ax.legend(loc="best", **kw)
    if not _covers(ax, leg):
        return leg
    for ncol in (2, 1):
        leg.remove()
        leg = ax.legend(loc="upper center", ncol=ncol, **kw)
        (x0, bottom), (x1, _) = _fraction(ax, leg)
        if x1 - x0 <= 1.0 and bottom >= 0.45:
            _raise_top(ax, bottom)
            return leg
    leg.remove()
    if outside == "below":
        return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), **kw)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), **kw)


def _overlaps_legend(ax, artist):
    legend = ax.get_legend()
    if legend is None:
        return False
    ax.figure.draw_without_rendering()
    return artist.get_window_extent().overlaps(legend.get_window_extent())


def note(ax, text):
    """Print ``text`` (a value) on the panel, where it covers no data and
    not the legend (draw the legend first)."""
    for x, y, ha, va in ((0.04, 0.05, "left", "bottom"), (0.96, 0.95, "right", "top"),
                         (0.04, 0.95, "left", "top"), (0.96, 0.05, "right", "bottom")):
        artist = ax.text(x, y, text, transform=ax.transAxes, ha=ha, va=va, fontsize=7)
        if not _covers(ax, artist) and not _overlaps_legend(ax, artist):
            return artist
        artist.remove()
    artist = ax.text(0.04, 0.95, text, transform=ax.transAxes, ha="left", va="top",
                     fontsize=7)
    _raise_top(ax, _fraction(ax, artist)[0, 1])
    return artist


#: Offsets (points) at which ``place_labels`` tries a label beside its
#: point, in turn, each with the alignment that keeps the text on its side.
LABEL_OFFSETS = tuple((d * dx, d * dy, ha, va) for d in (1.0, 2.5) for dx, dy, ha, va in (
    (3, 3, "left", "bottom"), (3, -3, "left", "top"), (-3, 3, "right", "bottom"),
    (-3, -3, "right", "top"), (0, 5, "center", "bottom"), (0, -5, "center", "top"),
    (5, 0, "left", "center"), (-5, 0, "right", "center")))


def place_labels(ax, points, taken, fontsize=5.5):
    """Label points where no text covers another: ``points`` holds ``(x, y,
    text, color)`` in data coordinates. For each point the offsets of
    ``LABEL_OFFSETS`` are tried in turn; the first whose box lies in the panel
    and overlaps neither a box of ``taken`` (the labels placed so far, in
    display coordinates, shared by the panels of a figure) nor another text
    of the panel is kept, the first that also covers no data where there is
    one; its box joins ``taken``. A label with no free place is left out. The
    figure must be laid out first (``draw_without_rendering``); the labels
    take no part in the layout, so it stays as it is. Returns the labels."""
    renderer = ax.figure.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    data = _data_points(ax)
    others = [t.get_window_extent(renderer) for t in ax.texts
              if t.get_visible() and t.get_text()]
    placed = []
    for x, y, text, color in points:
        label = ax.annotate(text, (x, y), xytext=LABEL_OFFSETS[0][:2],
                            textcoords="offset points", fontsize=fontsize, color=color)
        label.set_in_layout(False)
        free = clear = None
        for k, (dx, dy, ha, va) in enumerate(LABEL_OFFSETS):
            label.xyann = (dx, dy)
            label.set_horizontalalignment(ha)
            label.set_verticalalignment(va)
            box = label.get_window_extent(renderer).padded(1)
            inside = (box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0
                      and box.y1 <= frame.y1)
            if not inside or any(box.overlaps(b) for b in taken + others):
                continue
            free = k if free is None else free
            if not ((data[:, 0] >= box.x0) & (data[:, 0] <= box.x1) &
                    (data[:, 1] >= box.y0) & (data[:, 1] <= box.y1)).any():
                clear = k
                break
        chosen = clear if clear is not None else free
        if chosen is None:
            label.remove()
            continue
        dx, dy, ha, va = LABEL_OFFSETS[chosen]
        label.xyann = (dx, dy)
        label.set_horizontalalignment(ha)
        label.set_verticalalignment(va)
        taken.append(label.get_window_extent(renderer).padded(1))
        placed.append(label)
    return placed


class PlainLogFormatter(mticker.LogFormatterSciNotation):
    """Labels of a log axis that spans less than about a decade: plain
    numbers (0.02, 1.5) at the ticks matplotlib labels, not 2x10^-2."""

    def __call__(self, x, pos=None):
        return f"{x:.3g}" if super().__call__(x, pos) else ""


def tidy_log_axes(fig):
    """Plain-number labels on the log axes that span less than 1.5 decades
    within 1e-3 .. 1e4 (elsewhere powers of ten read better); below half a
    decade, where few of the log ticks fall in range, evenly chosen ticks."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() != "log":
                continue
            lo, hi = sorted(axis.get_view_interval())
            if not (lo > 0 and np.log10(hi / lo) < 1.5 and lo >= 1e-3 and hi < 1e4):
                continue
            if np.log10(hi / lo) < 0.5:
                axis.set_major_locator(mticker.MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
                axis.set_major_formatter(mticker.FuncFormatter(lambda x, _: f"{x:.3g}"))
                axis.set_minor_formatter(mticker.NullFormatter())
            else:
                axis.set_major_formatter(PlainLogFormatter(labelOnlyBase=False))
                axis.set_minor_formatter(PlainLogFormatter(labelOnlyBase=False))


def save(fig, pdf, png):
    tidy_log_axes(fig)
    fig.savefig(pdf)
    fig.savefig(png)
    plt.close(fig)
