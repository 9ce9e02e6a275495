"""figures/spec.py is the one home of the figures' design facts: the workflow's
choice of runs and the figure's drawing both follow it. Fig 4's density floor
is changed in the spec (a monkeypatch for the figure, an edited copy of the
repository for the workflow) and both must follow."""
import shutil
import subprocess
import sys

import numpy as np
import pytest

from figures import spec
from figures.common import FigureData
from test_figures import _points, draw, synthetic
from test_pipeline import REPO
from test_scales import engine_runs

QUICK_PHIS = (0.50, 0.54, 0.58, 0.60, 0.62, 0.64, 0.648, 0.652, 0.66)  # config.yaml, quick


def drawn_densities(name):
    fig = draw(name, FigureData(*synthetic()))
    return np.unique(np.round(np.concatenate([_points(ax)[0] for ax in fig.axes]), 6))


def test_fig4_draws_from_the_spec_floor_up(monkeypatch):
    assert drawn_densities("fig4").min() == pytest.approx(spec.PHI_MIN["fig4"])
    monkeypatch.setitem(spec.PHI_MIN, "fig4", 0.64)
    assert drawn_densities("fig4").min() == pytest.approx(0.64)


def fig4_run_densities(snakefile_dir, tmp_path):
    """The densities of the runs that the fig4 target of the quick scale
    aggregates (a dry run), by aspect ratio."""
    tmp_path.mkdir()
    out = subprocess.run([sys.executable, "-m", "snakemake", "--snakefile",
                          str(snakefile_dir / "Snakefile"), "fig4", "-n", "-p", "--cores", "1",
                          "--config", "scale=quick"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    aggregate = [line for line in out.stdout.splitlines()
                 if " -m analysis aggregate results/quick/datasets/fig4-runs.nc " in line]
    assert len(aggregate) == 1
    runs = [word for word in aggregate[0].split() if "/runs/" in word]
    assert runs and set(runs) <= set(engine_runs(out.stdout))
    densities = {}
    for path in runs:
        alpha = path.split("alpha~")[1].split("/")[0]
        densities.setdefault(alpha, set()).add(float(path.split("phi~")[1].split("/")[0]))
    return {alpha: sorted(phis) for alpha, phis in densities.items()}


@pytest.mark.slow  # starts Snakemake
def test_workflow_runs_fig4_from_the_spec_floor_up(tmp_path):
    expected = spec.densities_from("fig4", QUICK_PHIS)
    assert expected[0] == spec.PHI_MIN["fig4"]
    densities = fig4_run_densities(REPO, tmp_path / "here")
    assert densities == {"1.00": expected, "1.02": expected}

    copy = tmp_path / "copy"
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    for name in ("engine", "analysis", "figures", "workflow"):
        shutil.copytree(REPO / name, copy / name, ignore=ignore)
    for name in ("Snakefile", "config.yaml"):
        shutil.copy(REPO / name, copy / name)
    spec_file = copy / "figures" / "spec.py"
    text = spec_file.read_text()
    assert text.count('"fig4": 0.60') == 1
    spec_file.write_text(text.replace('"fig4": 0.60', '"fig4": 0.64'))
    moved = fig4_run_densities(copy, tmp_path / "there")
    higher = [p for p in QUICK_PHIS if p >= 0.64]
    assert moved == {"1.00": higher, "1.02": higher}
