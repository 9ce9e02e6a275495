"""The run viewer (figures/run.py, ``python -m figures run``) on a small real
run file, and the help text of every ``python -m figures`` option."""
import argparse
import subprocess
import sys

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from engine import Scene, output  # noqa: E402
from engine import run as engine_run  # noqa: E402
from engine.prepare import initial_state  # noqa: E402
from figures import run as viewer  # noqa: E402
from figures.common import _covers  # noqa: E402
from figures.__main__ import main, parsers  # noqa: E402

#: A small spheroid scene (every series, W included), as in tests/test_run.py,
#: so that the suite compiles its kernels once.
SCENE = Scene(N=64, alpha=1.5, phi=0.62, gammadot=1e-2, dt=0.1, seed=2)
SPEC = engine_run.RunSpec(warmup_strain=0.1, strain=0.2, sample_interval=0.01)


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("viewer") / "run.nc"
    # unrelaxed start: the warm-up removes the overlaps, FIRE is not needed here
    start = initial_state(SCENE, relax_overlaps=False)
    engine_run.execute(SCENE, SPEC, out, engine_run.RunOptions(initial_state=start))
    return out


@pytest.fixture(scope="module")
def ds(run_file):
    return viewer.read(run_file)


def _patches(ax, label):
    return [p for p in ax.patches if p.get_label() == label]


def test_default_panels_samples_mean_and_warmup(ds):
    fig = viewer.draw(ds)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in axes] == [viewer.label(n)
                                                for n in viewer.DEFAULT_SERIES]
    start, production, end = viewer.strain_window(ds)
    assert start == 0.0 and production == pytest.approx(0.1) and end == pytest.approx(0.3)
    # the series starts after the warm-up: the span marks what it does not hold
    assert ds["strain"].values[0] > production
    for ax, name in zip(axes, viewer.DEFAULT_SERIES):
        assert "strain" in ax.get_xlabel()
        assert ax.get_xlim() == pytest.approx((start, end))
        samples = [line for line in ax.lines if line.get_label() == viewer.SAMPLES_LABEL]
        assert len(samples) == 1
        np.testing.assert_array_equal(samples[0].get_xdata(), ds["strain"].values)
        np.testing.assert_allclose(samples[0].get_ydata(), viewer.sample_values(ds, name))
        mean = [line for line in ax.lines if line.get_label() == viewer.MEAN_LABEL]
        assert len(mean) == 1 and np.all(mean[0].get_ydata() == float(ds[name]))
        warmup = _patches(ax, viewer.WARMUP_LABEL)
        assert len(warmup) == 1
        x0 = warmup[0].get_x()  # a Rectangle in (data x, axes y) coordinates
        assert (x0, x0 + warmup[0].get_width()) == pytest.approx((start, production))
        printed = viewer.value_text(float(ds[name]), float(ds[f"{name}_err"]))
        shown = [t for t in ax.texts if printed in t.get_text()]
        assert len(shown) == 1, name
        assert _covers(ax, shown[0]) == 0, name  # printed clear of the data
    key = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert viewer.WARMUP_LABEL in key and viewer.MEAN_LABEL in key
    title = fig._suptitle.get_text()
    assert ds.attrs["code_version"] in title and f"{ds.attrs['steps']} steps" in title
    assert r"\alpha=1.5" in title and "N=64" in title
    plt.close(fig)


def test_quantities_are_the_run_summary_of_the_averaged_series(ds):
    """Each quantity's function of the averaged series is the file's own
    summary value: the viewer and engine.measure.summarise agree."""
    assert viewer.available(ds) == list(viewer.QUANTITIES)
    for name in viewer.QUANTITIES:
        assert viewer.value_of_averages(ds, name) == pytest.approx(float(ds[name]),
                                                                    rel=1e-12), name


def test_series_option_and_all(ds):
    fig = viewer.draw(ds, ["W", "frac_T", "wz_over_gammadot"])
    assert [ax.get_ylabel() for ax in fig.axes if ax.get_visible()] == [
        viewer.label("W"), viewer.label("frac_T"), viewer.label("wz_over_gammadot")]
    plt.close(fig)
    fig = viewer.draw(ds, ["all"])
    assert len([ax for ax in fig.axes if ax.get_visible()]) == len(viewer.QUANTITIES)
    plt.close(fig)


def test_no_warmup_no_span(ds):
    cold = ds.copy()
    cold.attrs = {**ds.attrs, "production_start_strain": ds.attrs["start_strain"]}
    fig = viewer.draw(cold)
    assert not any(_patches(ax, viewer.WARMUP_LABEL) for ax in fig.axes)
    key = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert viewer.WARMUP_LABEL not in key
    plt.close(fig)


def test_refused_series(ds):
    with pytest.raises(viewer.RunViewError, match="unknown series 'nope'"):
        viewer.draw(ds, ["nope"])
    spheres_like = ds.drop_vars("wbody2_series")  # what a sphere run lacks
    with pytest.raises(viewer.RunViewError, match="no W: it needs wbody2_series"):
        viewer.draw(spheres_like, ["W"])


def test_command_line_writes_png_and_pdf(run_file, tmp_path):
    png, pdf = tmp_path / "run.png", tmp_path / "run.pdf"
    result = subprocess.run([sys.executable, "-m", "figures", "run", str(run_file),
                             "--png", str(png), "--pdf", str(pdf), "--series", "p", "W"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 1000
    assert pdf.read_bytes()[:4] == b"%PDF"


def _error_line(capsys, argv):
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


def test_command_line_errors_are_one_line(run_file, tmp_path, capsys):
    png = str(tmp_path / "x.png")
    assert "is missing" in _error_line(capsys, ["run", str(tmp_path / "none.nc"),
                                                  "--png", png])
    garbage = tmp_path / "garbage.nc"
    garbage.write_text("not netCDF\n")
    assert "cannot be read" in _error_line(capsys, ["run", str(garbage), "--png", png])
    from analysis.aggregate import aggregate, write_runs

    runs = tmp_path / "runs.nc"
    write_runs(aggregate([str(run_file)]), runs)
    err = _error_line(capsys, ["run", str(runs), "--png", png])
    assert "not a run file" in err and "a set of runs" in err
    assert "unknown series" in _error_line(capsys, ["run", str(run_file), "--png", png,
                                                    "--series", "nope"])
    assert not (tmp_path / "x.png").exists()


def _undocumented(parser):
    """Options of ``parser`` without help, or (unless required or positional)
    without their default in the help."""
    bad = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        name = "/".join(action.option_strings) or action.dest
        text = (action.help or "").strip()
        if not text or (action.option_strings and not action.required
                        and "default" not in text):
            bad.append(name)
    return bad


def test_every_figures_option_has_help():
    commands = parsers()
    assert set(commands) == {"figure", "cost", "run"}
    for command, parser in commands.items():
        assert _undocumented(parser) == [], command
        text = parser.format_help()
        for action in parser._actions:
            for option in action.option_strings:
                assert option in text
    # the check catches an option added without help
    bare = argparse.ArgumentParser()
    bare.add_argument("--new")
    bare.add_argument("--quiet", action="store_true", help="say less")
    assert _undocumented(bare) == ["--new", "--quiet"]


@pytest.mark.parametrize("command", [[], ["cost"], ["run"]])
def test_help_of_each_command(command, capsys):
    with pytest.raises(SystemExit) as stop:
        main(command + ["--help"])
    assert stop.value.code == 0
    text = capsys.readouterr().out
    assert "--png" in text and "(required)" in text
    if command == ["run"]:
        assert "--series" in text and "default: p sigma v_over_w z" in text


def test_the_analysis_recomputes_every_summary_value_with_a_gamma_method_error(ds):
    """analysis.errors.run_estimates on a real run file: the same values the
    engine wrote (the functions of analysis.observables), each with a finite
    error and its flag (docs/errors.md)."""
    from analysis.errors import run_estimates

    found = run_estimates(ds)
    assert set(found) == set(viewer.QUANTITIES)
    for name, e in found.items():
        assert e["value"] == pytest.approx(float(ds[name]), rel=1e-12), name
        assert np.isfinite(e["error"]) and e["error"] >= 0, name
        assert isinstance(e["reliable"], bool) and e["dof"] > 0, name
