"""The cluster path of the pipeline without a cluster, and results that follow
code (docs/cluster.md):

- a run longer than slurm_max_runtime is split into segments, one job each,
  through Snakemake's generic cluster executor with a fake submit command;
  the run file at the end is bit for bit that of the same run in one job;
  so is that of a run whose accuracy rules end it inside a segment;
- editing analysis/ schedules fig 4's datasets and figure again, a comment
  in the engine or an edit of its command line nothing, a change of the
  engine's code its runs (in a copy of the repository, with every output of
  fig 4 marked up to date by ``snakemake --touch``).
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from engine import output

pytestmark = pytest.mark.slow  # the slow tier (docs/testing.md)

REPO = Path(__file__).resolve().parent.parent


def snakemake(*args, cwd, snakefile=REPO / "Snakefile", timeout=600):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.run([sys.executable, "-m", "snakemake", "--snakefile", str(snakefile)]
                          + list(args), cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=env)


def job_counts(log):
    """The table after Snakemake's "Job stats:" (its last one), down to total."""
    counts = {}
    for line in log[log.rfind("Job stats:"):].splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit():
            counts[parts[0]] = int(parts[1])
            if parts[0] == "total":
                break
    return counts


#: A smoke-sized spheroid run of 40 steps (N = 64, strain 0.4 at gammadot 0.1).
SCALE = "segments"
RUN = (f"results/{SCALE}/runs/alpha~1.02/phi~0.652/gammadot~1e-01/mu~inf/N~64.nc")
PARTICLE_STEPS = 40 * 64
#: With slurm_max_runtime = 60 minutes the run must take 3 jobs when the
#: model says it takes 6000 s (1.5 x 6000 s = 150 min; 51 min a segment).
MODEL_SECONDS = 6000
LIMIT_MINUTES = 60


def segment_config(tmp_path):
    config = yaml.safe_load((REPO / "config.yaml").read_text())
    config["scales"][SCALE] = dict(config["scales"]["smoke"], N=64, warmup_strain=0.1,
                                   production_strain=0.3, sample_interval=0.02,
                                   gammadots=[0.1])
    config["scale"] = SCALE
    config["slurm_max_runtime"] = LIMIT_MINUTES
    # a fake engine speed: the cost model thinks the run takes MODEL_SECONDS
    speed = tmp_path / "slow_engine.yaml"
    speed.write_text(yaml.safe_dump({"speeds": [
        {"alpha": alpha, "integrator": integrator,
         "particle_steps_per_second": PARTICLE_STEPS / MODEL_SECONDS}
        for alpha in (1.0, 1.02) for integrator in ("heun", "verlet")]}))
    config["engine_speed"] = str(speed)
    path = tmp_path / "segments.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


def test_a_run_in_three_segments_through_a_cluster_equals_one_job(tmp_path):
    config = segment_config(tmp_path)
    cluster, local = tmp_path / "cluster", tmp_path / "local"
    cluster.mkdir()
    local.mkdir()
    submit = tmp_path / "fake_submit.sh"
    submit.write_text("#!/usr/bin/env bash\nbash \"$1\" >/dev/null 2>&1\n"
                      "echo fake-$RANDOM\n")
    submit.chmod(0o755)

    split = snakemake(RUN, "--configfile", str(config), "--executor", "cluster-generic",
                      "--cluster-generic-submit-cmd", str(submit), "--jobs", "1",
                      "--latency-wait", "5", "--seconds-between-status-checks", "1",
                      "-p", cwd=cluster)
    log = split.stdout + split.stderr
    assert split.returncode == 0, log[-8000:]
    assert job_counts(log) == {"run_segment": 2, "run": 1, "total": 3}
    commands = [line for line in log.splitlines() if "-m engine run" in line]
    assert len(commands) == 3
    assert "--stop-at-fraction 1/3" in commands[0] and "--resume-from" not in commands[0]
    assert "--stop-at-fraction 2/3" in commands[1]
    assert "--resume-from" in commands[1] and "segment~1-of-3.npz" in commands[1]
    assert "--stop-at-fraction" not in commands[2]
    assert "--resume-from" in commands[2] and "segment~2-of-3.npz" in commands[2]
    # a cluster executor runs the jobs: each stops before its time limit
    assert all("--max-wall-time" in command for command in commands)
    runtimes = [int(r) for r in re.findall(r"runtime=(\d+)", log)]
    assert runtimes and max(runtimes) <= LIMIT_MINUTES
    run_dir = (cluster / RUN).parent
    # the segments are temporary, no checkpoint is left (only the hidden engine locks)
    assert [p.name for p in run_dir.iterdir() if not p.name.startswith(".")] == ["N~64.nc"]

    whole = snakemake(RUN, "--configfile", str(config), "--config",
                      "slurm_max_runtime=100000", "--cores", "1", "-p", cwd=local)
    log = whole.stdout + whole.stderr
    assert whole.returncode == 0, log[-8000:]
    assert job_counts(log) == {"run": 1, "total": 1}
    assert "-m engine run" in log and "--max-wall-time" not in log  # no limit here

    a, b = output.read_run(local / RUN), output.read_run(cluster / RUN)
    assert a.attrs["resumes"] == 0 and b.attrs["resumes"] == 2
    assert a.attrs["steps"] == b.attrs["steps"] == 40
    assert set(a.data_vars) == set(b.data_vars)
    for name in ("final_pos", "final_quat", "final_vel", "final_omega", "p", "p_err",
                 "v_over_w", "W", "frac_T", "z"):
        assert name in a.data_vars, name
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)

    again = snakemake(RUN, "-n", "--configfile", str(config), cwd=cluster)
    assert "Nothing to be done" in again.stdout, again.stdout[-3000:]
    # another limit splits the run in 2: a changed set of inputs, which Snakemake
    # reruns; `--touch` keeps the finished run (docs/cluster.md)
    limit = ["--config", "slurm_max_runtime=80"]
    again = snakemake(RUN, "-n", "--configfile", str(config), *limit, cwd=cluster)
    assert job_counts(again.stdout) == {"run_segment": 1, "run": 1, "total": 2}
    assert "Set of input files has changed since last execution" in again.stdout
    touched = snakemake(RUN, "--touch", "--cores", "1", "--configfile", str(config),
                        *limit, cwd=cluster)
    assert touched.returncode == 0, touched.stderr[-3000:]
    again = snakemake(RUN, "-n", "--configfile", str(config), *limit, cwd=cluster)
    assert "Nothing to be done" in again.stdout, again.stdout[-3000:]


#: An accuracy-decided run of the same scene: targets checked every 0.2 of
#: strain, at most 12 (1210 steps with the warm-up); the model says this
#: longest run takes 8000 s, so with the 60-minute limit it is cut into 4
#: segments (1.5 x 8000 s = 200 min; 51 min a segment).
ACCURACY = {"check_every": 0.2, "production": {"N": {
    "targets": {"p": "10%"}, "min_strain": 0.2, "max_strain": 12.0}}}
LONGEST_STEPS = 1210


def test_an_accuracy_run_in_segments_passes_its_end_on(tmp_path):
    """Segments carry the accuracy rules: they cut the longest run the rules
    allow, the rules end the run inside one of them, the segments after it
    only pass its state on, and the run file is that of the same run in one
    job."""
    config_path = segment_config(tmp_path)
    config = yaml.safe_load(config_path.read_text())
    config["scales"][SCALE]["accuracy"] = ACCURACY
    Path(config["engine_speed"]).write_text(yaml.safe_dump({"speeds": [
        {"alpha": alpha, "integrator": integrator,
         "particle_steps_per_second": LONGEST_STEPS * 64 / 8000}
        for alpha in (1.0, 1.02) for integrator in ("heun", "verlet")]}))
    config_path.write_text(yaml.safe_dump(config))
    split_dir, whole_dir = tmp_path / "split", tmp_path / "whole"
    split_dir.mkdir()
    whole_dir.mkdir()

    split = snakemake(RUN, "--configfile", str(config_path), "--cores", "1", "-p",
                      cwd=split_dir)
    log = split.stdout + split.stderr
    assert split.returncode == 0, log[-8000:]
    assert job_counts(log) == {"run_segment": 3, "run": 1, "total": 4}
    commands = [line for line in log.splitlines() if "-m engine run" in line]
    assert all("--target p=10%" in c and "--max-strain 12" in c for c in commands)
    assert [f"--stop-at-fraction {k}/4" in c for k, c in zip((1, 2, 3), commands)] \
        == [True] * 3

    whole = snakemake(RUN, "--configfile", str(config_path), "--config",
                      "slurm_max_runtime=100000", "--cores", "1", cwd=whole_dir)
    assert whole.returncode == 0, (whole.stdout + whole.stderr)[-8000:]
    a, b = output.read_run(whole_dir / RUN), output.read_run(split_dir / RUN)
    assert a.attrs["stop_reason"] == b.attrs["stop_reason"] == "targets reached"
    assert a.attrs["resumes"] == 0 and b.attrs["resumes"] == 3
    # the rules ended the run in segment 2 or 3: the later jobs passed it on
    ends = [LONGEST_STEPS * k // 4 for k in (1, 2, 3)]
    assert ends[0] < a.attrs["steps"] <= ends[-1], (ends, a.attrs["steps"])
    segment_logs = sorted((split_dir / "results" / SCALE / "logs").rglob(
        "N~64.segment~*-of-4.log"))
    assert len(segment_logs) == 3
    assert "its accuracy rules ended it" in segment_logs[-1].read_text()
    assert a.attrs["steps"] == b.attrs["steps"] < LONGEST_STEPS
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def copy_repository(destination):
    """The workflow and the package sources (not the numba cache)."""
    destination.mkdir()
    for name in ("Snakefile", "config.yaml"):
        shutil.copy2(REPO / name, destination / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.pyc")
    for name in ("workflow", "engine", "analysis", "figures"):
        shutil.copytree(REPO / name, destination / name, ignore=ignore)
    return destination / "Snakefile"


def test_code_changes_schedule_what_depends_on_them(tmp_path):
    snakefile = copy_repository(tmp_path / "repo")
    work = tmp_path / "work"
    work.mkdir()

    def dry_run():
        out = snakemake("fig4", "-n", "--cores", "1", "--config", "scale=smoke",
                        cwd=work, snakefile=snakefile)
        assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
        return out.stdout

    def accept():
        """Mark every output up to date (records the code it was made with)."""
        out = snakemake("fig4", "--touch", "-F", "--cores", "1", "--config",
                        "scale=smoke", cwd=work, snakefile=snakefile)
        assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]

    everything = dry_run()
    for line in everything.splitlines():
        if line.strip().startswith("output:"):
            for path in line.split(":", 1)[1].split(","):
                (work / path.strip()).parent.mkdir(parents=True, exist_ok=True)
                (work / path.strip()).touch()
    accept()
    assert "Nothing to be done" in dry_run()

    # Snakemake compares a small input's content, not only its mtime: edit it
    with open(snakefile.parent / "analysis" / "fits.py", "a") as handle:
        handle.write("# an edit of the fits\n")
    counts = job_counts(dry_run())
    assert counts.get("extrapolate_figure") == 1 and counts.get("figure") == 1
    assert "run" not in counts

    accept()  # e.g. a change known to leave the results as they are
    assert "Nothing to be done" in dry_run()
    # A comment in the engine, or any edit of its command line, is no code
    # of the results (engine/sources.py): nothing to do.
    with open(snakefile.parent / "engine" / "integrate.py", "a") as handle:
        handle.write("# a comment in the engine\n")
    with open(snakefile.parent / "engine" / "cli.py", "a") as handle:
        handle.write("HELP_ONLY = 'an edit of the command line'\n")
    assert "Nothing to be done" in dry_run()
    # A change of the engine's code reruns every run.
    with open(snakefile.parent / "engine" / "forces.py", "a") as handle:
        handle.write("EXTRA_CONSTANT = 1.0\n")
    stdout = dry_run()
    counts = job_counts(stdout)
    assert counts.get("run") == job_counts(everything)["run"] > 0
    assert counts.get("figure") == 1
    assert "Params have changed since last execution" in stdout
