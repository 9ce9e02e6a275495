"""The figure modules (docs/figures.md) drawn from synthetic datasets with the layout of
the pipeline's: runs along ``run`` (analysis/aggregate.py), extrapolations over
``alpha, phi, mu, N`` (analysis/fits.py) and phi_J along ``alpha``
(analysis/__main__.py). Checks panels, axis labels and scales, that missing data
say so instead of failing, plotted values against the known ones, and the
command line."""
import importlib
import math
import subprocess
import sys

import matplotlib
import numpy as np
import pytest
import xarray as xr

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis.aggregate import write_runs  # noqa: E402
from analysis.fits import EXTRAPOLATED  # noqa: E402
from analysis.study import load as load_study  # noqa: E402
from figures.common import NO_DATA, UNUSABLE, FigureData, load  # noqa: E402

STUDY = load_study()

ALPHAS = (1.0, 1.02, 1.5)
PHI_J = {1.0: 0.648, 1.02: 0.652, 1.5: 0.70}
PHIS = (0.50, 0.58, 0.60, 0.62, 0.64, 0.648, 0.652, 0.66, 0.70)
RATES = (1e-7, 1e-6, 1e-5, 1e-4)
N_SMALL, N_LARGE = 256, 1024
B = 0.5  # the exponent of every synthetic Q = Q0 + a gammadot^b


def q0(name, alpha, phi):
    """The known gammadot -> 0 value of each quantity."""
    d, e = phi - 0.6, alpha - 1.0
    return {
        "p": 1e-3 + 0.01 * d, "sigma": 1e-3 + 0.005 * d, "eta": 2.0 + 10 * d,
        "v": 1e-3, "w": 2e-3, "v_over_w": 0.5 + d + 0.1 * e,
        "W": math.nan if e == 0 else 1.0 + e,
        "wz_over_gammadot": -0.5 / alpha ** 4,
        "frac_T": 1.5 - d - e, "frac_X": -1.0 + d + e, "frac_R": 0.5 + 0.2 * e,
        "gRT": -0.8 + d, "vC_over_gammadot": 1.0 + d,
    }[name]


AMPLITUDE = {"p": 1.0, "sigma": 0.5, "eta": -50.0, "v": 0.1, "w": 0.1, "v_over_w": 5.0,
             "W": 3.0, "wz_over_gammadot": 10.0, "frac_T": 2.0, "frac_X": -2.0,
             "frac_R": 1.0, "gRT": 1.0, "vC_over_gammadot": -5.0}


def scenes(rates=RATES):
    """(alpha, phi, gammadot, mu, N) of every synthetic run: the phi grid at
    mu = inf, N = 256 for every alpha; mu = 0.1 at alpha = 1.02; N = 1024 at
    each phi_J."""
    out = []
    for alpha in ALPHAS:
        for phi in PHIS:
            for g in rates:
                out.append((alpha, phi, g, math.inf, N_SMALL))
                if alpha == 1.02:
                    out.append((alpha, phi, g, 0.1, N_SMALL))
        out += [(alpha, PHI_J[alpha], g, math.inf, N_LARGE) for g in rates]
    return out


def synthetic(unconverged=(), rates=RATES, fits=None):
    """Runs, extrapolations and phi_J datasets with known values;
    ``unconverged`` lists (name, alpha) whose fit at phi_J is marked as not
    converged with a runaway Q0 = 100; ``fits`` sets {(name, alpha): (Q0,
    Q0_err, converged)} at phi_J."""
    runs = scenes(rates)
    variables = {}
    for name in AMPLITUDE:
        values = np.array([q0(name, a, phi) + AMPLITUDE[name] * g ** B
                           for a, phi, g, _, _ in runs])
        variables[name] = ("run", values)
        variables[f"{name}_err"] = ("run", 0.01 * np.abs(values) + 1e-4)
    coords = {key: ("run", np.array([s[k] for s in runs], dtype=np.int64 if key == "N"
                                    else float))
              for k, key in enumerate(("alpha", "phi", "gammadot", "mu", "N"))}
    runs_ds = xr.Dataset(variables, coords=coords)
    runs_ds["wall_time"] = ("run", np.ones(len(runs)))
    runs_ds["source_file"] = ("run", np.array([f"run{k}.nc" for k in range(len(runs))],
                                              dtype=object))

    mus, Ns = [0.1, math.inf], [N_SMALL, N_LARGE]
    present = {(a, phi, mu, N) for a, phi, _, mu, N in runs}
    shape = (len(ALPHAS), len(PHIS), len(mus), len(Ns))
    ex = {}
    for name in EXTRAPOLATED:
        fields = {k: np.full(shape, np.nan) for k in ("0", "0_err", "a", "a_err", "b", "b_err")}
        converged = np.zeros(shape, dtype=bool)
        for i, a in enumerate(ALPHAS):
            for j, phi in enumerate(PHIS):
                for k, mu in enumerate(mus):
                    for m, N in enumerate(Ns):
                        value = q0(name, a, phi)
                        if (a, phi, mu, N) not in present or not np.isfinite(value):
                            continue
                        fields["0"][i, j, k, m] = value
                        fields["0_err"][i, j, k, m] = 0.01
                        fields["a"][i, j, k, m] = AMPLITUDE[name]
                        fields["a_err"][i, j, k, m] = 0.1
                        fields["b"][i, j, k, m] = B
                        fields["b_err"][i, j, k, m] = 0.05
                        converged[i, j, k, m] = True
                        if (name, a) in unconverged and phi == PHI_J[a]:
                            fields["0"][i, j, k, m] = 100.0
                            fields["0_err"][i, j, k, m] = 1e4
                            converged[i, j, k, m] = False
                        if (name, a) in (fits or {}) and phi == PHI_J[a]:
                            (fields["0"][i, j, k, m], fields["0_err"][i, j, k, m],
                             converged[i, j, k, m]) = fits[(name, a)]
        dims = ("alpha", "phi", "mu", "N")
        for key, values in fields.items():
            ex[f"{name}_{key}"] = (dims, values)
        ex[f"{name}_converged"] = (dims, converged)
    ex_ds = xr.Dataset(ex, coords={"alpha": list(ALPHAS), "phi": list(PHIS), "mu": mus,
                                   "N": Ns})

    phi_J = xr.Dataset({
        "phi_J": ("alpha", [PHI_J[a] + 1e-4 for a in ALPHAS]),
        "phi_J_err": ("alpha", [np.nan, np.nan, 0.003]),
        "phi_J_used": ("alpha", [PHI_J[a] for a in ALPHAS]),
        "method": ("alpha", np.array(["configured", "configured", "exponent"])),
        "configured": ("alpha", [True, True, False]),
    }, coords={"alpha": list(ALPHAS)})
    return runs_ds, ex_ds, phi_J


@pytest.fixture(scope="module")
def data():
    return FigureData(*synthetic())


def draw(name, data):
    return importlib.import_module(f"figures.{name}").draw(data)


def visible_axes(fig):
    return [ax for ax in fig.axes if ax.get_visible()]


def texts(ax):
    return " ".join(t.get_text() for t in ax.texts)


GD, PHI, ALPHA = r"$\dot\gamma$", r"$\phi$", r"$\alpha$"
# figure: [(x label, y label (substring), x scale, y scale) per panel]
EXPECTED = {
    "fig2": [(PHI, r"$\sigma/\dot\gamma$", "linear", "log"),
             (r"$\phi/\phi_J(\alpha)$", r"$\sigma/\dot\gamma$", "linear", "log")],
    "fig3": [(PHI, r"$v/\omega$", "linear", "linear"), (PHI, r"$v/\omega$", "linear", "linear"),
             (GD, r"$v/\omega$", "log", "linear"), (PHI, r"$W$", "linear", "linear")],
    "fig4": [(PHI, r"$T/\langle v_C^2\rangle$", "linear", "linear"),
             (PHI, r"$X/\langle v_C^2\rangle$", "linear", "linear"),
             (PHI, r"$R/\langle v_C^2\rangle$", "linear", "linear")],
    "fig5": [(GD, r"$p$", "log", "log"), (ALPHA, r"$\phi_J$", "linear", "linear")],
    "fig6": [(ALPHA, r"$W_0$", "linear", "linear"), (ALPHA, r"$[v/\omega]_0$", "linear", "linear"),
             (ALPHA, r"\langle v_C^2\rangle", "linear", "linear"),
             (ALPHA, r"$-[\omega_z/\dot\gamma]_0$", "linear", "linear")],
    "fig7": [(PHI, r"$v/\omega$", "linear", "linear")],
    "fig8": [(GD, r"$v/\dot\gamma$", "log", "log"), (GD, r"$\omega/\dot\gamma$", "log", "log")],
    "fig9": [(GD, r"$v_C/\dot\gamma$", "log", "log"), (GD, r"$v_C/\dot\gamma$", "log", "log")],
    "fig10": [(PHI, r"$g_{RT}$", "linear", "linear")],
    "fig11": [(GD, r"$W$", "log", "linear"), (GD, r"$v/\omega$", "log", "linear"),
              (GD, r"$-\omega_z/\dot\gamma$", "log", "linear")],
}


@pytest.mark.parametrize("name", sorted(EXPECTED, key=lambda n: int(n[3:])))
def test_panels_labels_scales(name, data):
    fig = draw(name, data)
    try:
        axes = visible_axes(fig)
        expected = EXPECTED[name]
        assert len(axes) == len(expected)
        assert fig.get_size_inches()[0] in (3.4, 7.0)  # one column or the page
        for k, (ax, (xlabel, ylabel, xscale, yscale)) in enumerate(zip(axes, expected)):
            where = f"{name} panel {chr(ord('a') + k)}"
            assert ax.get_xlabel() == xlabel, where
            assert ylabel in ax.get_ylabel(), (where, ax.get_ylabel())
            assert ax.get_xscale() == xscale, where
            assert ax.get_yscale() == yscale, where
            assert NO_DATA not in texts(ax), where  # the synthetic data cover every panel
            assert ax.lines or ax.collections, where
            if len(axes) > 1:  # letters above the axes, not over the data
                assert ax.get_title(loc="left") == f"({chr(ord('a') + k)})", where
                assert not any(t.get_text().startswith("(") for t in ax.texts), where
    finally:
        plt.close(fig)


def _legend_texts(legend):
    return [t.get_text() for t in legend.get_texts()] if legend is not None else []


def test_fig3_d_carries_the_legend_of_shear_rates(data):
    fig = draw("fig3", data)
    labels = _legend_texts(visible_axes(fig)[3].get_legend())
    plt.close(fig)
    assert len(labels) == len(RATES)
    assert all(r"\dot\gamma" in label for label in labels)


def test_fig3_c_prints_the_extrapolated_value(data):
    fig = draw("fig3", data)
    text = texts(visible_axes(fig)[2])
    plt.close(fig)
    assert rf"= {q0('v_over_w', 1.02, 0.652):.3g}" in text and r"[v/\omega]_0" in text


def test_fig3_phi_J_lines(data):
    fig = draw("fig3", data)
    a, b = visible_axes(fig)[:2]
    lines = [[line.get_xdata()[0] for line in ax.lines if line.get_linestyle() == "--"
              and np.ptp(line.get_xdata()) == 0] for ax in (a, b)]
    plt.close(fig)
    assert np.isclose(lines[0], 0.648).any() and np.isclose(lines[1], 0.652).any()


def _points(ax):
    """All plotted (x, y) data points of a panel, lines of data only."""
    xs, ys = [], []
    for line in ax.lines:
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        if line.get_transform() is ax.transData and x.size:
            xs.append(x)
            ys.append(y)
    return (np.concatenate(xs), np.concatenate(ys)) if xs else (np.array([]), np.array([]))


def test_fig6_d_minus_wz_with_the_spheres_reference(data):
    fig = draw("fig6", data)
    d = visible_axes(fig)[3]
    reference = _study_marks(d)
    x, y = _points(d)
    plt.close(fig)
    assert [(m.get_xdata()[0], m.get_ydata()[0]) for m in reference] == \
        [(1.0, -STUDY.value("S10", "wz_over_gammadot"))], "the study's spheres' 1/2"
    for alpha in ALPHAS:  # plotted as -[wz/gammadot]0, positive
        assert np.isclose(y[np.isclose(x, alpha)], -q0("wz_over_gammadot", alpha, 0)).any()


def _study_marks(ax):
    """The study's published values drawn in a panel (figures.common.study_mark)."""
    return [line for line in ax.lines if str(line.get_label()).startswith("study")]


# figure, panel, study row, variable, plotted sign, x of the star (None: the
# gammadot -> 0 edge of a rate axis; "phi_J": phi_J(1.02))
STUDY_MARKS = [
    ("fig3", 2, "S5", "v_over_w", 1, None),
    ("fig4", 0, "S3", "frac_T", 1, 0.648), ("fig4", 1, "S3", "frac_X", 1, 0.648),
    ("fig4", 2, "S3", "frac_R", 1, 0.648),
    ("fig6", 0, "S6", "W", 1, 1.02), ("fig6", 1, "S5", "v_over_w", 1, 1.02),
    ("fig6", 2, "S4", "frac_T", 1, 1.02), ("fig6", 2, "S4", "frac_X", 1, 1.02),
    ("fig6", 2, "S4", "frac_R", 1, 1.02), ("fig6", 3, "S10", "wz_over_gammadot", -1, 1.0),
    ("fig10", 0, "S7", "gRT", 1, "phi_J"),
    ("fig11", 2, "S10", "wz_over_gammadot", -1, None),
]


@pytest.mark.parametrize("name, panel, row, variable, sign, x", STUDY_MARKS)
def test_study_values_are_drawn_as_references(name, panel, row, variable, sign, x, data):
    """Each published value of the study (analysis/study.yaml) is a star
    labelled "study" at its place in the panel that plots that quantity."""
    fig = draw(name, data)
    ax = visible_axes(fig)[panel]
    marks = _study_marks(ax)
    labels = [t.get_text() for legend in [ax.get_legend(), *fig.legends] if legend
              for t in legend.get_texts()]
    plt.close(fig)
    y = sign * STUDY.value(row, variable)
    hits = [m for m in marks if np.isclose(m.get_ydata()[0], y)]
    assert hits, (name, panel, row, [m.get_ydata() for m in marks])
    mark = hits[0]
    assert mark.get_marker() == "*" and str(mark.get_label()) in labels
    if x is None:  # on the left edge, in axes coordinates
        assert mark.get_transform() is not ax.transData and mark.get_xdata()[0] == 0
    else:
        assert np.isclose(mark.get_xdata()[0], PHI_J[1.02] if x == "phi_J" else x)


def test_study_marks_follow_the_study_file(data, monkeypatch):
    """The stars come from analysis/study.yaml, not from the figure code."""
    import figures.common as common

    monkeypatch.setattr(common, "study_value", lambda row, variable: 0.123)
    monkeypatch.setattr(importlib.import_module("figures.fig6"), "study_value",
                        lambda row, variable: 0.123)
    fig = draw("fig6", data)
    ys = [m.get_ydata()[0] for ax in visible_axes(fig) for m in _study_marks(ax)]
    plt.close(fig)
    assert np.allclose(np.abs(ys), 0.123) and len(ys) == 6


def test_fig6_a_ellipsoids_only_and_known_values(data):
    fig = draw("fig6", data)
    a = visible_axes(fig)[0]
    x, y = _points(a)
    plt.close(fig)
    assert not np.isclose(x, 1.0).any()
    for alpha in (1.02, 1.5):
        assert np.isclose(y[np.isclose(x, alpha)], q0("W", alpha, PHI_J[alpha])).any()


def _legend_of(ax):
    return _legend_texts(ax.get_legend())


def test_fig6_an_unconverged_fit_is_not_drawn_as_a_limit():
    """v/w at alpha 1.5 with a runaway, unconverged fit (Q0 = 100): drawn as
    its value at the lowest rate reached (open, labelled so), not as Q0."""
    fig = draw("fig6", FigureData(*synthetic(unconverged=[("v_over_w", 1.5)])))
    b = visible_axes(fig)[1]
    labels, (_, hi) = _legend_of(b), b.get_ylim()
    opened = [line for line in b.lines if line.get_markerfacecolor() == "none"]
    plt.close(fig)
    assert hi < 10 and any(UNUSABLE in label for label in labels)
    lowest = q0("v_over_w", 1.5, PHI_J[1.5]) + AMPLITUDE["v_over_w"] * RATES[0] ** B
    assert np.isclose(opened[0].get_xdata(), [1.5]).all()
    assert np.isclose(opened[0].get_ydata(), [lowest]).all()


def test_fig6_no_usable_fit_shows_the_lowest_rate_on_a_readable_axis():
    """Panel a with no usable W0 at all: the values at the lowest rate
    reached, labelled with that rate, on an axis without an offset, the
    study's W0 on it too."""
    fig = draw("fig6", FigureData(*synthetic(unconverged=[("W", 1.02), ("W", 1.5)])))
    a = visible_axes(fig)[0]
    fig.draw_without_rendering()
    labels, (lo, hi) = _legend_of(a), a.get_ylim()
    offset = a.yaxis.get_major_formatter().get_offset()
    x, y = _points(a)
    plt.close(fig)
    assert offset == "" and lo < STUDY.value("S6", "W") < hi and hi < 10
    assert any(UNUSABLE in label and "lowest" in label and "1e-07" in label
               for label in labels)
    assert not np.isclose(y, 100.0).any()


def test_fig6_c_a_fraction_outside_its_range_is_not_a_limit():
    """T0 = -1.8 +- 2.5 at alpha 1.02, 'converged': T >= 0, so not drawn as
    the gammadot -> 0 value; the value at the lowest rate is, open."""
    data = FigureData(*synthetic(fits={("frac_T", 1.02): (-1.8, 2.5, True)}))
    fig = draw("fig6", data)
    c = visible_axes(fig)[2]
    x, y = _points(c)
    opened = [line for line in c.lines if line.get_markerfacecolor() == "none"
              and line.get_color() == "C0"]
    plt.close(fig)
    assert not np.isclose(y, -1.8).any()
    assert opened and np.isclose(opened[0].get_xdata(), [1.02]).all()


def test_fig6_marks_fits_that_do_not_reach_the_study_regime():
    """At the quick scale's rates (1e-4..1e-2) the fits are labelled with
    their rates and each panel says they are not the study's gammadot -> 0
    values (the comparison's gate, 1e-6); at 1e-7..1e-4 nothing is said.
    The caption is said once above the panels where all panels with fits
    share it, else at the head of each legend."""
    for rates, marked in (((1e-4, 1e-3, 3e-3, 1e-2), True), (RATES, False)):
        fig = draw("fig6", FigureData(*synthetic(rates=rates)))
        shared = fig.get_suptitle()
        for ax in visible_axes(fig):
            title = shared or ax.get_legend().get_title().get_text()
            assert ("not the study's" in title) == marked, (rates, title)
            assert "fit" in title and f"{rates[0]:.0e}" in title
            if shared:
                assert ax.get_legend().get_title().get_text() == ""
        plt.close(fig)


def test_fig5_spheres_big_open_circles(data):
    fig = draw("fig5", data)
    a = visible_axes(fig)[0]
    spheres = [line for line in a.lines if "spheres" in str(line.get_label())
               or line.get_marker() == "o" and line.get_markerfacecolor() == "none"]
    plt.close(fig)
    assert spheres and spheres[0].get_marker() == "o"
    assert spheres[0].get_markersize() > matplotlib.rcParams["lines.markersize"]


def test_fig11_c_uses_the_large_N_runs(data):
    fig = draw("fig11", data)
    c = visible_axes(fig)[2]
    x, y = _points(c)
    plt.close(fig)
    sphere = -(q0("wz_over_gammadot", 1.0, 0.648) + AMPLITUDE["wz_over_gammadot"]
               * np.array(RATES) ** B)
    assert np.isclose(y[:, None], sphere[None, :]).any(axis=0).all()


def _without(ds, alpha):
    return ds.isel(run=np.flatnonzero(~np.isclose(ds["alpha"].values, alpha)))


def test_missing_panel_says_so():
    runs, ex, phi_J = synthetic()
    fig = draw("fig3", FigureData(_without(runs, 1.02), ex, phi_J))
    a, b, c, d = visible_axes(fig)
    assert NO_DATA not in texts(a)
    for ax in (b, c, d):
        assert NO_DATA in texts(ax)
    assert b.get_xlabel() == PHI and c.get_xscale() == "log"  # still labelled
    plt.close(fig)


@pytest.mark.parametrize("name", sorted(EXPECTED, key=lambda n: int(n[3:])))
def test_no_runs_at_all(name):
    runs, ex, _ = synthetic()
    empty = FigureData(runs.isel(run=[]), ex.isel(alpha=[]), xr.Dataset())
    fig = draw(name, empty)
    axes = visible_axes(fig)
    assert len(axes) == len(EXPECTED[name])
    assert all(NO_DATA in texts(ax) for ax in axes)
    plt.close(fig)


def test_command_line_writes_pdf_and_png(tmp_path):
    runs, ex, phi_J = synthetic()
    write_runs(runs, tmp_path / "runs.nc")
    ex.to_netcdf(tmp_path / "ex.nc", engine="netcdf4")
    parts = []
    for k, alpha in enumerate(ALPHAS):
        path = tmp_path / f"alpha~{alpha:.2f}.nc"
        phi_J.isel(alpha=[k]).to_netcdf(path, engine="netcdf4")
        parts.append(str(path))
    loaded = load(tmp_path / "runs.nc", tmp_path / "ex.nc", parts)
    assert loaded.phi_J_of(1.02) == 0.652
    pdf, png = tmp_path / "fig4.pdf", tmp_path / "fig4.png"
    result = subprocess.run(
        [sys.executable, "-m", "figures", "fig4", "--runs", str(tmp_path / "runs.nc"),
         "--extrapolations", str(tmp_path / "ex.nc"), "--phi-j", *parts, "--pdf", str(pdf),
         "--png", str(png)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert pdf.read_bytes()[:4] == b"%PDF" and pdf.stat().st_size > 1000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 1000


def test_command_line_unknown_figure(tmp_path):
    result = subprocess.run([sys.executable, "-m", "figures", "fig99", "--runs", "r.nc",
                             "--extrapolations", "e.nc", "--pdf", "a.pdf", "--png", "a.png"],
                            capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert result.returncode == 2 and "fig99" in result.stderr


def _vertical_lines(ax):
    return [line.get_xdata()[0] for line in ax.lines if line.get_linestyle() == "--"
            and len(line.get_xdata()) and np.ptp(line.get_xdata()) == 0]


@pytest.mark.parametrize("name, panel, alphas", [
    ("fig2", 0, (1.0, 1.02)), ("fig3", 3, (1.02,)), ("fig4", 0, (1.02,)),
    ("fig4", 2, (1.02,)), ("fig7", 0, (1.02,)), ("fig10", 0, (1.02,))])
def test_phi_J_lines_on_density_axes(name, panel, alphas, data):
    fig = draw(name, data)
    lines = _vertical_lines(visible_axes(fig)[panel])
    plt.close(fig)
    for alpha in alphas:
        assert np.isclose(lines, PHI_J[alpha]).any(), (name, panel, alpha)


def test_fig2_b_line_at_phi_over_phi_J_one_and_a_key_of_rates_and_alphas(data):
    fig = draw("fig2", data)
    b = visible_axes(fig)[1]
    lines = _vertical_lines(b)
    labels = _legend_texts(fig.legends[0])
    plt.close(fig)
    assert np.isclose(lines, 1.0).any()
    assert sum(r"\dot\gamma" in label for label in labels) == 3  # spanning rates
    assert sum(r"\alpha" in label for label in labels) == 2


def _markers(ax):
    """(marker, face colour) of every data line of a panel that has markers
    (the study's reference stars are not data)."""
    return {(line.get_marker(), str(line.get_markerfacecolor())) for line in ax.lines
            if line.get_marker() not in (None, "None", "none", "", "_")
            and line not in _study_marks(ax)}


@pytest.mark.parametrize("name, panel, expected", [
    ("fig3", 0, {"o"}), ("fig3", 1, {"s"}), ("fig3", 2, {"s"}), ("fig3", 3, {"s"}),
    ("fig7", 0, {"s"}), ("fig10", 0, {"s", "o"})])  # fig10: spheres as the reference
def test_one_marker_per_aspect_ratio(name, panel, expected, data):
    """Spheres circles, alpha = 1.02 squares, in every figure."""
    fig = draw(name, data)
    markers = {m for m, _ in _markers(visible_axes(fig)[panel])}
    plt.close(fig)
    assert markers == expected


@pytest.mark.parametrize("name", ["fig8", "fig9"])
def test_spheres_open_circles_ellipsoids_squares(name, data):
    fig = draw(name, data)
    for ax in visible_axes(fig):
        lines = {label: handle.lines[0]
                 for handle, label in zip(*ax.get_legend_handles_labels())}
        spheres = [v for k, v in lines.items() if "spheres" in k]
        ellipsoids = [v for k, v in lines.items() if "1.02" in k]
        assert spheres and spheres[0].get_marker() == "o"
        assert spheres[0].get_markerfacecolor() == "none"
        assert ellipsoids and ellipsoids[0].get_marker() == "s"
    plt.close(fig)


@pytest.mark.parametrize("name", sorted(EXPECTED, key=lambda n: int(n[3:])))
def test_legends_and_printed_values_cover_no_data(name, data):
    from figures.common import _covers

    fig = draw(name, data)
    try:
        for k, ax in enumerate(visible_axes(fig)):
            legend = ax.get_legend()
            if legend is not None and legend.get_bbox_to_anchor() is ax.bbox:
                assert _covers(ax, legend) == 0, (name, k)
            for text in ax.texts:
                assert _covers(ax, text) == 0, (name, k, text.get_text())
    finally:
        plt.close(fig)


def test_fig3_c_says_when_the_fit_did_not_converge():
    fig = draw("fig3", FigureData(*synthetic(unconverged=[("v_over_w", 1.02)])))
    c = visible_axes(fig)[2]
    text = texts(c)
    dotted = [line for line in c.lines if line.get_linestyle() == ":"]
    plt.close(fig)
    assert r"[v/\omega]_0" in text and "no usable fit (did not converge)" in text and dotted


def test_fig3_c_prints_the_rates_of_the_fit_and_whether_it_is_the_limit():
    """[v/w]0 from a fit over 1e-4..1e-2 is printed with those rates and as
    not the study's gammadot -> 0 value (S5 needs 1e-6); over 1e-7..1e-4 it
    is the value."""
    fig = draw("fig3", FigureData(*synthetic(rates=(1e-4, 1e-3, 3e-3, 1e-2))))
    high = texts(visible_axes(fig)[2])
    plt.close(fig)
    fig = draw("fig3", FigureData(*synthetic()))
    low = texts(visible_axes(fig)[2])
    plt.close(fig)
    assert "fit over" in high and "1e-04..1e-02" in high
    assert "not the study's" in high and "lowest rate 1e-04 > 1e-06" in high
    assert "fit over" in low and "1e-07..1e-04" in low and "not the study's" not in low


def test_fig5_b_configured_open_determined_with_error_bars(data):
    fig = draw("fig5", data)
    b = visible_axes(fig)[1]
    labels = _legend_texts(b.get_legend())
    opened = [line for line in b.lines if line.get_label() == "configured"]
    plt.close(fig)
    assert "configured" in labels and any("q" in label for label in labels)
    assert np.allclose(opened[0].get_xdata(), [1.0, 1.02])


def test_fig11_one_legend_with_alphas_reference_and_unconverged():
    fig = draw("fig11", FigureData(*synthetic(unconverged=[("W", 1.5)])))
    axes = visible_axes(fig)
    labels = _legend_texts(fig.legends[0]) if fig.legends else []
    reference = [line for line in _study_marks(axes[2])
                 if np.isclose(line.get_ydata()[0], -STUDY.value("S10", "wz_over_gammadot"))]
    n_text = texts(axes[2]) + " " + axes[2].get_title(loc="right")
    plt.close(fig)
    assert all(ax.get_legend() is None for ax in axes)
    assert [label for label in labels if r"\alpha" in label] == \
        [rf"$\alpha={a:g}$" for a in ALPHAS]
    assert UNUSABLE in labels
    assert any(label.startswith("study: spheres 1/2") for label in labels)
    assert reference and f"N={N_LARGE}" in n_text


def test_narrow_log_axes_get_plain_labels(tmp_path):
    """Less than half a decade: evenly chosen plain ticks; about a decade:
    plain numbers at the log ticks; several decades: powers of ten."""
    from figures.common import PlainLogFormatter, save

    fig, (narrow, decade, wide) = plt.subplots(1, 3)
    for ax, top in ((narrow, 1.5), (decade, 8.0), (wide, 1e4)):
        ax.loglog([1e-3, 1e-2], [1.0, top], "o")
    save(fig, tmp_path / "f.pdf", tmp_path / "f.png")
    narrow_labels = [narrow.yaxis.get_major_formatter()(y) for y in narrow.get_yticks()]
    assert len([t for t in narrow_labels if t]) >= 3
    assert not any("^" in t or r"\times" in t for t in narrow_labels)
    assert isinstance(decade.yaxis.get_major_formatter(), PlainLogFormatter)
    assert not isinstance(wide.yaxis.get_major_formatter(), PlainLogFormatter)
