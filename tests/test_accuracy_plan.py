"""The strains accuracy targets are expected to need (analysis/accuracy.py,
ErrorModel; workflow/rules/accuracy.smk): the measured error per strain of
synthetic run files, the expected-strain formula on a tiny error file, a
bad target refused by the workflow with one line, and the engine command
of a large-N run carrying its targets."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from analysis import __main__ as cli
from analysis.accuracy import (ErrorModel, error_per_strain_document, load_error_model,
                               reliable_strain)
from timeseries.stopping import Target

REPO = Path(__file__).resolve().parent.parent

#: A tiny error file: sigma_1 = 0.01 (absolute) and 2 % (relative) at N = 1024,
#: falling as N^-0.5; the error reliable from strain 0.6 at 1e-5, 1.0 at 1e-3.
ERRORS = {
    "reference_N": 1024,
    "observables": {
        "wz_over_gammadot": {"N_exponent": 0.5, "sigma_1": 0.01, "sigma_1_relative": 0.02,
                             "reliable_strain": {1.0e-5: {"strain": 0.6},
                                                 1.0e-3: {"strain": 1.0}}},
        "v_over_w": {"N_exponent": 0.5, "sigma_1": 0.004, "sigma_1_relative": 0.008,
                     "reliable_strain": None},
    },
}


@pytest.fixture
def model(tmp_path):
    path = tmp_path / "errors.yaml"
    path.write_text(yaml.safe_dump(ERRORS))
    return load_error_model(path)


def test_expected_strain_is_the_clamped_target_strain_or_reliability(model):
    wz = Target("wz_over_gammadot", error=0.005)
    # N = 1024: (0.01 / 0.005)^2 = 4, within [0.25, 10]
    assert model.expected_strain([wz], 1024, 1e-5, 0.25, 10.0) == pytest.approx(4.0)
    # N = 4096: sigma_1 halves, (0.005 / 0.005)^2 = 1 > reliable 0.6
    assert model.expected_strain([wz], 4096, 1e-5, 0.25, 10.0) == pytest.approx(1.0)
    # N = 65536: the target strain 1/16 is below the reliability strain: 0.6
    assert model.target_strain(wz, 65536) == pytest.approx(1 / 16)
    assert model.expected_strain([wz], 65536, 1e-5, 0.25, 10.0) == pytest.approx(0.6)
    # the reliability strain of the nearest measured rate: 1.0 at 5e-4, 0.6 below 1e-5
    assert model.expected_strain([wz], 65536, 5e-4, 0.25, 10.0) == pytest.approx(1.0)
    assert model.expected_strain([wz], 65536, 1e-8, 0.25, 10.0) == pytest.approx(0.6)
    # the bounds, and the rounding up to whole checks
    assert model.expected_strain([wz], 65536, 1e-5, 0.8, 10.0) == pytest.approx(0.8)
    assert model.expected_strain([wz], 1024, 1e-5, 0.25, 3.0) == pytest.approx(3.0)
    assert model.expected_strain([wz], 65536, 1e-5, 0.25, 10.0, check_every=0.25) \
        == pytest.approx(0.75)


def test_relative_targets_and_unmeasured_reliability(model):
    relative = Target("wz_over_gammadot", relative=0.01)   # 2 % at strain 1: strain 4
    assert model.expected_strain([relative], 1024, 1e-5, 0.0, 10.0) == pytest.approx(4.0)
    # v_over_w has no reliability strain measured: the run is expected to go to its maximum
    loose = Target("v_over_w", error=0.1)
    assert model.expected_strain([loose], 1024, 1e-5, 0.0, 2.0) == pytest.approx(2.0)
    # several targets: the longest
    assert model.expected_strain([relative, Target("wz_over_gammadot", error=0.002)],
                                 1024, 1e-5, 0.0, 100.0) == pytest.approx(25.0)
    with pytest.raises(ValueError, match="no measured error of 'p'"):
        model.expected_strain([Target("p", relative=0.01)], 1024, 1e-5, 0.0, 1.0)


def _run_file(path, N, seed, interval=0.01, samples=200):
    """A run file with a white-noise wz series and wz_over_gammadot whose
    error is 0.32 / sqrt(N) at a production strain of 2 (c = 0.32 sqrt(2 / N))."""
    x = np.random.default_rng(seed).standard_normal(samples)
    ds = xr.Dataset(
        {"wz_series": ("strain", -5e-5 + 1e-6 * x),
         "wz_over_gammadot": ((), -0.5, {"error_reliable": 1}),
         "wz_over_gammadot_err": ((), 0.32 / math.sqrt(N))},
        coords={"strain": 1.0 + interval * np.arange(1, samples + 1)},
        attrs={"alpha": 1.02, "phi": 0.652, "gammadot": 1e-4, "mu": math.inf, "N": N,
               "sample_interval": interval})
    ds.to_netcdf(path, engine="netcdf4")
    return path


def test_the_measured_document_recovers_the_N_scaling(tmp_path):
    paths = [_run_file(tmp_path / f"N{N}.nc", N, seed) for seed, N in enumerate((256, 1024))]
    paths.append(_run_file(tmp_path / "N512.nc", 512, 7))
    document = error_per_strain_document(paths, 1024, 1e-4, "test")
    wz = document["observables"]["wz_over_gammadot"]
    assert wz["N_exponent"] == pytest.approx(0.5, abs=1e-3)
    assert wz["sigma_1"] == pytest.approx(0.32 * math.sqrt(2 / 1024), rel=1e-2)
    assert wz["sigma_1_relative"] == pytest.approx(0.32 * math.sqrt(2 / 1024) / 0.5, rel=1e-2)
    assert sorted(wz["by_N"]) == [256, 512, 1024]
    # white noise: err ~ 1/sqrt(S), so c of the first half is that of the whole
    # (each blocking error of 100-200 samples uncertain by about 15-25 %)
    assert wz["half_to_whole"] == pytest.approx(1.0, abs=0.4)
    # white noise: the block-length criterion is first met with blocks of 8 at
    # 64-80 samples (prefixes every 10 samples): strain 0.7 or 0.8
    reliable = wz["reliable_strain"][1e-4]
    assert reliable["runs"] == 3 and reliable["reliable_fraction"] == 1.0
    assert 0.7 <= reliable["strain"] <= 0.8


def test_reliable_strain_of_a_series_too_correlated_is_none():
    x = np.cumsum(np.random.default_rng(3).standard_normal(100))   # a random walk
    assert reliable_strain(x, 0.01) is None


def test_the_cli_writes_the_document_and_refuses_bad_input(tmp_path, capsys):
    (tmp_path / "runs").mkdir()
    _run_file(tmp_path / "runs" / "a.nc", 256, 1)
    _run_file(tmp_path / "runs" / "b.nc", 1024, 2)
    out = tmp_path / "errors.yaml"
    assert cli.main(["error-per-strain", str(tmp_path / "runs"), "--out", str(out)]) == 0
    model = load_error_model(out)
    assert isinstance(model, ErrorModel) and "wz_over_gammadot" in model.observables
    assert "error-per-strain" in model.source["command"]
    bad = tmp_path / "not-a-run.nc"
    xr.Dataset({"x": ((), 1.0)}).to_netcdf(bad, engine="netcdf4")
    assert cli.main(["error-per-strain", str(bad), "--out", str(out)]) == 2
    assert "is not a run file" in capsys.readouterr().err


def test_the_committed_error_file_loads_with_every_figure_observable():
    model = load_error_model(REPO / "workflow" / "error_per_strain.yaml")
    for name in ("p", "sigma", "v_over_w", "W", "wz_over_gammadot", "frac_T", "frac_X",
                 "frac_R", "gRT", "vC_over_gammadot"):
        assert model.sigma_1(name, 1024) > 0 and 0.2 < model.entry(name)["N_exponent"] < 0.8


# --------------------------------------------------------------------------
# the workflow


def snakemake(*args, cwd):
    return subprocess.run([sys.executable, "-m", "snakemake", "--snakefile",
                           str(REPO / "Snakefile"), *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


def accuracy_config(tmp_path, production=None, warmup=True):
    """The smoke scale with targets on its N_large (256) runs and an auto warm-up."""
    config = yaml.safe_load((REPO / "config.yaml").read_text())
    scale = dict(config["scales"]["smoke"])
    scale["accuracy"] = {
        "check_every": 0.01,
        "production": production or {"N_large": {
            "targets": {"wz_over_gammadot": 0.006, "p": "2%"},
            "min_strain": 0.01, "max_strain": 0.04}}}
    if warmup:
        scale["accuracy"]["warmup"] = {"min_strain": 0.0, "max_strain": 0.02,
                                       "observables": ["p", "sigma"]}
    config["scales"]["accuracy"] = scale
    config["scale"] = "accuracy"
    path = tmp_path / "accuracy.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


RUN = "results/accuracy/runs/alpha~1.02/phi~0.652/gammadot~1e-01/mu~inf/N~{N}.nc"


@pytest.mark.slow
def test_the_command_of_a_large_run_carries_its_targets(tmp_path):
    config = accuracy_config(tmp_path)
    out = snakemake(RUN.format(N=256), RUN.format(N=128), "-n", "-p", "--configfile",
                    str(config), cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    commands = {line.split(" --N ")[1].split()[0]: line
                for line in out.stdout.splitlines() if "-m engine run" in line}
    large, standard = commands["256"], commands["128"]
    for option in ("--target p=2%", "--target wz_over_gammadot=0.006", "--min-strain 0.01",
                   "--max-strain 0.04"):
        assert option in large and option not in standard, option
    for command in (large, standard):   # the auto warm-up is every run's
        assert "--warmup auto --warmup-min-strain 0 --warmup-max-strain 0.02" in command
        assert "--warmup-observables p,sigma" in command and "--check-every 0.01" in command
    # the same configuration gives the same command (the run is reproducible)
    again = snakemake(RUN.format(N=256), "-n", "-p", "--configfile", str(config), cwd=tmp_path)
    assert large in again.stdout


@pytest.mark.slow
def test_the_estimate_uses_the_expected_strains_and_says_so(tmp_path):
    config = accuracy_config(tmp_path, warmup=False)
    out = snakemake("estimate", "--cores", "1", "--configfile", str(config), cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    model = load_error_model(REPO / "workflow" / "error_per_strain.yaml")
    expected = model.expected_strain(
        [Target("wz_over_gammadot", error=0.006), Target("p", relative=0.02)], 256, 1e-2,
        0.01, 0.04, 0.01)
    rows = {line.split()[0]: line.split() for line in out.stdout.splitlines()
            if line.split() and line.split()[0] in ("128", "256")}
    assert float(rows["256"][4]) == pytest.approx(expected, rel=1e-2)
    assert float(rows["128"][4]) == pytest.approx(0.04)      # production_strain
    assert int(rows["256"][5]) == int(rows["256"][1]) > 0    # all decided by accuracy
    assert "runs at N_large: production = clamp(" in out.stdout


@pytest.mark.parametrize("targets, message", [
    ({"wz_over_gammadot": "two%"}, "accuracy.production.N_large.targets.wz_over_gammadot"),
    ({"wz_over_gammadot": -0.1}, "accuracy.production.N_large.targets.wz_over_gammadot"),
    ({"no_such_value": 0.1}, "no measured error of 'no_such_value'"),
])
@pytest.mark.slow
def test_a_bad_target_is_refused_with_one_line(tmp_path, targets, message):
    config = accuracy_config(tmp_path, production={"N_large": {
        "targets": targets, "min_strain": 0.01, "max_strain": 0.04}})
    out = snakemake("estimate", "-n", "--configfile", str(config), cwd=tmp_path)
    assert out.returncode != 0
    errors = [line for line in out.stderr.splitlines() if line.startswith("error: config:")]
    assert len(errors) == 1 and message in errors[0], out.stderr[-2000:]
    assert "Traceback" not in out.stderr


@pytest.mark.slow
def test_crossed_strain_bounds_are_refused(tmp_path):
    config = accuracy_config(tmp_path, production={"N_large": {
        "targets": {"wz_over_gammadot": 0.006}, "min_strain": 0.5, "max_strain": 0.04}})
    out = snakemake("estimate", "-n", "--configfile", str(config), cwd=tmp_path)
    errors = [line for line in out.stderr.splitlines() if line.startswith("error: config:")]
    assert out.returncode != 0 and len(errors) == 1 and "exceeds max_strain" in errors[0]


@pytest.mark.slow
def test_a_run_too_long_for_one_job_keeps_its_targets_in_every_segment(tmp_path):
    """A run whose longest strains need several jobs is split into segments
    that all carry its accuracy rules (tests/test_cluster.py runs one)."""
    config_path = accuracy_config(tmp_path, warmup=False)
    config = yaml.safe_load(config_path.read_text())
    speed = tmp_path / "slow_engine.yaml"   # the model thinks every run takes hours
    speed.write_text(yaml.safe_dump({"speeds": [
        {"alpha": alpha, "integrator": integrator, "particle_steps_per_second": 0.1}
        for alpha in (1.0, 1.02) for integrator in ("heun", "verlet")]}))
    config.update(engine_speed=str(speed), slurm_max_runtime=60)
    config_path.write_text(yaml.safe_dump(config))
    out = snakemake(RUN.format(N=256), "-n", "-p", "--configfile", str(config_path),
                    cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    commands = [line for line in out.stdout.splitlines() if "-m engine run" in line]
    assert commands and any("--stop-at-fraction" in c for c in commands)
    assert all("--target p=2%" in c and "--max-strain 0.04" in c for c in commands)


@pytest.mark.slow
def test_targets_of_a_class_without_runs_are_refused(tmp_path):
    config_path = accuracy_config(tmp_path, warmup=False)
    config = yaml.safe_load(config_path.read_text())
    config["scales"]["accuracy"]["N_large"] = config["scales"]["accuracy"]["N"]
    config_path.write_text(yaml.safe_dump(config))
    out = snakemake("estimate", "-n", "--configfile", str(config_path), cwd=tmp_path)
    errors = [line for line in out.stderr.splitlines() if line.startswith("error: config:")]
    assert out.returncode != 0 and len(errors) == 1 and "N_large equals N" in errors[0]
