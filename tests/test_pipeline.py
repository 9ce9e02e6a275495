"""The Snakemake pipeline: lint, dry runs of every scale, config validation,
and the smoke scale end to end (every dataset and every figure file)."""
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis.aggregate import open_runs

#: Every test here starts Snakemake: the slow tier (docs/testing.md).
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parent.parent
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile")]
FIGURES = ["fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11"]


def snakemake(*args, cwd, timeout=600):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.run(SNAKEMAKE + list(args), cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=env)


def test_lint_is_clean(tmp_path):
    out = snakemake("--lint", cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "Congratulations" in out.stdout + out.stderr


@pytest.mark.parametrize("scale", ["smoke", "quick",
                                   pytest.param("paper", marks=pytest.mark.slow)])
def test_dry_run_builds_the_dag(tmp_path, scale):
    start = time.perf_counter()
    out = snakemake("-n", "--cores", "2", "--config", f"scale={scale}", cwd=tmp_path)
    elapsed = time.perf_counter() - start
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "run" in out.stdout and "figure" in out.stdout
    assert elapsed < 60, f"{scale} DAG took {elapsed:.0f} s"


@pytest.mark.slow
@pytest.mark.parametrize("config", [[], ["--config", "scale=paper"]],
                         ids=["profile alone", "profile and --config"])
def test_dry_run_with_slurm_profile(tmp_path, config):
    """The README's command, alone and with --config (which replaces a
    profile's `config:`): every run stops before its time limit
    (--max-wall-time), no job asks for more than slurm_max_runtime, and at the
    paper scale the long runs are split into segments that continue from one
    another."""
    out = snakemake("-n", "-p", "--profile", str(REPO / "workflow" / "profiles" / "slurm"),
                    *config, cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "Job stats" in out.stdout
    commands = [line for line in out.stdout.splitlines() if "-m engine run" in line]
    assert commands and all("--max-wall-time" in line for line in commands)
    runtimes = [int(r) for r in re.findall(r"\bruntime=(\d+)", out.stdout)]
    assert runtimes and max(runtimes) <= 2880  # config.yaml's slurm_max_runtime
    segments = [line for line in commands if "--stop-at-fraction" in line]
    resumed = [line for line in commands if "--resume-from" in line]
    if config:
        assert max(runtimes) > 2000 and segments  # long runs fill their jobs
        assert any("--stop-at-fraction 1/" in line for line in segments)
        for line in resumed:
            assert re.search(r"--resume-from \S+\.segment~\d+-of-\d+\.npz", line), line
        assert len(resumed) == len(segments)  # every segment but the first, and the end
    else:
        assert not segments and not resumed  # the quick scale fits in single jobs


def test_one_figure_needs_only_its_runs(tmp_path):
    """fig4 pulls in the runs it draws (and the rate chain below them), not
    the grid of the other figures."""
    all_jobs = snakemake("-n", "--cores", "2", "--config", "scale=quick", cwd=tmp_path)
    fig4 = snakemake("fig4", "-n", "--cores", "2", "--config", "scale=quick", cwd=tmp_path)
    assert fig4.returncode == 0, fig4.stderr[-2000:]

    def runs(out):
        for line in out.stdout.splitlines():
            parts = line.split()
            if parts[:1] == ["run"] and len(parts) == 2 and parts[1].isdigit():
                return int(parts[1])
        raise AssertionError(out.stdout[-2000:])

    assert 0 < runs(fig4) < runs(all_jobs)


@pytest.mark.parametrize("override, message", [
    ("scale=huge", "huge"),
    ("wall_limit=maybe", "wall_limit"),
])
def test_bad_config_is_refused_with_a_clear_message(tmp_path, override, message):
    out = snakemake("-n", "--cores", "1", "--config", override, cwd=tmp_path)
    assert out.returncode != 0
    assert message in out.stdout + out.stderr


def test_bad_scale_value_is_refused(tmp_path):
    text = (REPO / "config.yaml").read_text().replace("    N: 128\n", "    N: 127\n", 1)
    config = tmp_path / "bad.yaml"
    config.write_text(text)
    out = snakemake("-n", "--cores", "1", "--configfile", str(config), "--config",
                    "scale=smoke", cwd=tmp_path)
    assert out.returncode != 0
    assert "127" in out.stdout + out.stderr


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    work = tmp_path_factory.mktemp("smoke")
    out = snakemake("--cores", "2", "--config", "scale=smoke", cwd=work, timeout=1200)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-4000:]
    return work / "results" / "smoke"


@pytest.mark.slow
def test_smoke_scale_builds_every_figure(smoke):
    for figure in FIGURES:
        for ext in ("pdf", "png"):
            path = smoke / "figures" / f"{figure}.{ext}"
            assert path.is_file() and path.stat().st_size > 1000, path


@pytest.mark.slow
def test_smoke_datasets_have_the_expected_variables(smoke):
    with xr.open_dataset(smoke / "runs.nc", engine="netcdf4") as runs:
        for name in ("p", "sigma", "eta", "v", "w", "v_over_w", "W", "wz_over_gammadot",
                     "frac_T", "frac_X", "frac_R", "gRT", "vC_over_gammadot", "z",
                     "power_in", "power_dissipated"):
            assert name in runs and f"{name}_err" in runs, name
        for coordinate in ("alpha", "phi", "gammadot", "mu", "N"):
            assert coordinate in runs.dims and runs[coordinate].attrs["long_name"]
        assert "code_version" in runs and "aggregate" in runs.attrs["history"]
        first = open_runs(smoke / "runs.nc").isel(run=0)
        scene = {key: first[key].item() for key in ("alpha", "phi", "gammadot", "mu", "N")}
        assert runs["p"].sel(scene).item() == first["p"].item()  # selectable by scene
    with xr.open_dataset(smoke / "extrapolations.nc", engine="netcdf4") as ex:
        for name in ("W", "v_over_w", "frac_T", "wz_over_gammadot"):
            assert f"{name}_0" in ex and f"{name}_0_err" in ex
    with xr.open_dataset(smoke / "phi_J.nc", engine="netcdf4") as phi_J:
        assert {"phi_J", "phi_J_err", "phi_J_used", "method"} <= set(phi_J.data_vars)
        assert 1.0 in phi_J["alpha"].values and 1.02 in phi_J["alpha"].values


@pytest.mark.slow
def test_smoke_comparison_has_a_row_for_every_study_entry(smoke):
    import csv

    from analysis.compare import VERDICTS
    from analysis.study import load

    with open(smoke / "comparison.csv", newline="") as handle:
        table = list(csv.DictReader(handle))
    assert [row["id"] for row in table] == load().ids
    assert all(row["verdict"] in VERDICTS for row in table)
    assert (smoke / "comparison.md").read_text().startswith("# Comparison with the study")


@pytest.mark.slow
def test_smoke_report_holds_every_figure_with_its_caption(smoke):
    """`snakemake --report` after the smoke build: one HTML file with the
    workflow description, every figure's PNG under its own caption, and the
    cost study (figure, summary, table)."""
    import json
    import re

    work = smoke.parent.parent
    report = work / "report.html"
    out = snakemake("--report", str(report), "--config", "scale=smoke", cwd=work,
                    timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    html = report.read_text()
    assert "Shear-driven jamming of bidisperse frictionless prolate spheroids" in html
    results = json.loads(re.search(r"var results = (\{.*?\});?\n", html).group(1))
    for figure in FIGURES:
        entry = results[f"results/smoke/figures/{figure}.png"]
        assert entry["mime_type"] == "image/png" and entry["labels"] == {"figure": figure}
        # the caption chosen for this figure, its template fully rendered
        assert entry["caption"].startswith(f"<p><strong>Fig. {figure[3:]}:"), figure
        assert "{" not in entry["caption"] and "smoke" in entry["caption"]
    for path, start in (("figures/cost.png", "What accuracy costs"),
                        ("cost-summary.md", "Cost study: summary"),
                        ("cost.csv", "Cost study: the full table")):
        assert start in results[f"results/smoke/{path}"]["caption"], path
    categories = json.loads(re.search(r"var categories = (\{.*?\});?\n", html).group(1))
    assert set(categories) == {"Figures", "Cost study", "Comparison with the study"}


@pytest.mark.slow
def test_smoke_figure_through_generic_cluster_executor(tmp_path):
    """The cluster path without a cluster: Snakemake's generic cluster
    executor with a fake submit command that runs each job script at once
    and prints a job id (fig 8 at the smoke scale)."""
    submit = tmp_path / "fake_submit.sh"
    submit.write_text("#!/usr/bin/env bash\nbash \"$1\" >/dev/null 2>&1\n"
                      "echo fake-$RANDOM\n")
    submit.chmod(0o755)
    # the runs get --max-wall-time, as on a cluster: a first job that compiles
    # the engine on a loaded machine may stop at it, and its retry resumes
    out = snakemake("fig8", "--executor", "cluster-generic",
                    "--cluster-generic-submit-cmd", str(submit), "--jobs", "2",
                    "--latency-wait", "5", "--retries", "2", "--config", "scale=smoke",
                    cwd=tmp_path, timeout=900)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-4000:]
    for ext in ("pdf", "png"):
        assert (tmp_path / "results" / "smoke" / "figures" / f"fig8.{ext}").is_file()


@pytest.mark.parametrize("scale", ["smoke", "quick",
                                   pytest.param("paper", marks=pytest.mark.slow)])
def test_dry_run_of_the_cost_study(tmp_path, scale):
    out = snakemake("cost", "-n", "--cores", "2", "--config", f"scale={scale}",
                    cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    counts = {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit():
            counts[parts[0]] = int(parts[1])
    # every series (4+ time steps x 2 integrators, 4 tolerances, 4 strains, 3 N)
    # with the variants equal to the reference run once
    assert counts.get("cost_run", 0) >= 4 * 2 + 4 + 4 + 3 - 3
    assert counts.get("cost_table") == 1 and counts.get("cost_figure") == 1


def test_estimate_prints_cpu_hours_without_running_anything(tmp_path):
    out = snakemake("--cores", "1", "estimate", "--config", "scale=paper", cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    rows, critical = {}, {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if (len(parts) in (5, 6) and parts[1].isdigit()
                and parts[0] in set(FIGURES) | {"cost", "total", "headline"}):
            rows[parts[0]] = (int(parts[1]), float(parts[3]))
            if len(parts) == 6:
                critical[parts[0]] = float(parts[5])
    assert set(FIGURES) | {"cost", "total"} <= set(rows), out.stdout[-3000:]
    # the critical path: of every figure (not of the cost study), the
    # whole scale's no shorter than any figure's, printed with its runs
    assert set(critical) == set(FIGURES) | {"total", "headline"}, out.stdout[-3000:]
    assert critical["total"] == max(critical.values())
    assert rows["headline"] == rows["fig8"] and critical["headline"] == critical["fig8"]
    assert "critical path" in out.stdout and "Make-span on P cores" in out.stdout
    runs, hours = rows.pop("total")
    assert max(h for _, h in rows.values()) <= hours <= sum(h for _, h in rows.values())
    assert max(n for n, _ in rows.values()) <= runs <= sum(n for n, _ in rows.values())
    assert "Assumption: phi_J not yet determined" in out.stdout
    assert not (tmp_path / "results" / "paper" / "runs").exists()  # nothing ran
    assert "total" in (tmp_path / "results" / "paper" / "logs" / "estimate.log").read_text()


@pytest.mark.slow
def test_smoke_cost_study_end_to_end(smoke):
    """The whole study at the smoke scale (part of the default target, under
    a minute): every series in the table, CPU times and deviations, the
    figure."""
    import pandas as pd

    results = smoke
    table = pd.read_csv(results / "cost.csv")
    assert {"reference", "standard", "dt-heun", "dt-verlet", "tolerance", "strain",
            "N"} == set(table["series"])
    ok = table[table["status"] == "ok"]
    assert (ok["cpu_per_strain"] > 0).all()
    for name in ("p", "v_over_w", "W", "frac_T", "frac_X", "frac_R"):
        assert np.isfinite(ok[f"{name}_dev"]).all()
    assert set(table["status"]) <= {"ok", "unstable", "estimate"}
    for ext in ("pdf", "png"):
        assert (results / "figures" / f"cost.{ext}").stat().st_size > 1000
    assert "Cheapest within" in (results / "cost-summary.md").read_text()
