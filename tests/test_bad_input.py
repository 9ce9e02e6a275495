"""Hard cases (issue #6), part 5: bad input everywhere.

Every command refuses bad input with ONE line on stderr that starts with
``error:`` and names the problem and the file (exit status 2; 1 for
Snakemake), and a failed command damages nothing already written: no output,
checkpoint or aggregate is created, overwritten, truncated or deleted.

Covered here beyond tests/test_cli_run.py, tests/test_run.py and
tests/test_pipeline.py: the remaining scene and run values on the command
line; unreadable, truncated, empty, foreign and malformed netCDF files for
``--init-from``; foreign files as checkpoints; the analysis steps
(``aggregate``, ``extrapolate``, ``phi-j``, ``merge-phi-j``) and a figure on
missing, unreadable and foreign datasets; malformed values in config.yaml.
"""
import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis.__main__ import main as analysis_main
from engine import checkpoint as ckpt
from engine import run
from figures.__main__ import main as figures_main

from hard_report import record
from test_cli_run import run_main
from test_pipeline import REPO, snakemake
from test_run import SHORT, SPHERE, SPHEROID, _start

#: Command-line arguments of the run that the bad files are fed to (SPHERE, SHORT).
RUN_ARGS = ["--N", "64", "--alpha", "1", "--phi", "0.62", "--gammadot", "1e-2", "--dt",
            "0.1", "--seed", "2", "--warmup-strain", "0.1", "--strain", "0.2",
            "--sample-interval", "0.02", "--quiet"]


def assert_one_line_error(status, err, *names, code=2):
    """Exit ``code``, exactly one line on stderr starting with ``error:``,
    containing every one of ``names``, and no traceback."""
    assert status == code, err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("error: ") and "Traceback" not in err, err
    for name in names:
        assert str(name) in err, (name, err)
    record("bad input: one-line errors", "longest message (characters)", len(err))


def snapshot(folder):
    """Every file below ``folder`` (lock files aside) with its bytes and
    modification time: compared before and after a failed command."""
    return {str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(Path(folder).rglob("*"))
            if p.is_file() and not p.name.endswith(".lock")}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A complete sphere run and spheroid run (short, unrelaxed starts)."""
    folder = tmp_path_factory.mktemp("runs")
    paths = {}
    for name, scene in (("sphere", SPHERE), ("spheroid", SPHEROID)):
        paths[name] = folder / f"{name}.nc"
        run.execute(scene, SHORT, paths[name],
                    run.RunOptions(initial_state=_start(scene)))
    return paths


def make_bad_file(kind, folder, good):
    """A bad input file of the given kind in ``folder``, made from the good
    run file ``good``; returns its path."""
    path = folder / f"{kind}.nc"
    data = Path(good).read_bytes()
    if kind == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "text":
        path.write_text("not a netCDF file\n")
    elif kind == "folder":
        path.mkdir()
    elif kind == "foreign":
        xr.Dataset({"x": ("a", [1.0, 2.0])}, attrs={"N": 64}).to_netcdf(path, engine="netcdf4")
    elif kind in ("wrong shape", "bad shear rate", "NaN position"):
        with xr.open_dataset(good, engine="netcdf4") as ds:
            ds = ds.load()
        if kind == "wrong shape":
            vel = ds["final_vel"].isel(particle=slice(0, 10)).rename(particle="some")
            ds = ds.drop_vars("final_vel").assign(final_vel=vel)
        elif kind == "bad shear rate":
            ds.attrs["gammadot"] = "fast"
        else:
            ds["final_pos"][3, 1] = np.nan
        ds.to_netcdf(path, engine="netcdf4")
    elif kind == "npy":
        path = folder / "array.npy"
        np.save(path, np.arange(5.0))
    elif kind == "npz without metadata":
        path = folder / "other.npz"
        np.savez(path, a=np.arange(3))
    elif kind == "npz with foreign metadata":
        path = folder / "foreign.npz"
        np.savez(path, meta=np.array(json.dumps(["not", "a", "dict"])))
    else:  # pragma: no cover
        raise ValueError(kind)
    return path


# ----------------------------------------------------------------------------
# Scene and run values on the command line
# ----------------------------------------------------------------------------

@pytest.mark.parametrize("option, value, message", [
    ("--alpha", "0.5", "alpha = 0.5"), ("--alpha", "inf", "alpha = inf"),
    ("--phi", "0", "phi = 0.0"), ("--gammadot", "inf", "gammadot = inf"),
    ("--mu", "nan", "NaN"), ("--k-e", "0", "k_e = 0.0"), ("--k-d", "-1", "k_d = -1.0"),
    ("--dt", "0", "dt = 0.0"), ("--dt", "inf", "dt = inf"), ("--dt", "1e-3x", "not a number"),
    ("--contact-tolerance", "0.5", "contact_tolerance = 0.5"), ("--skin", "0", "skin = 0.0"),
    ("--seed", "-1", "seed = -1"), ("--N", "8", "N = 8 is too small"),
    ("--N", "1e3", "not an integer"), ("--sample-interval", "0", "sample_interval = 0"),
    ("--checkpoint-every", "0", "checkpoint_every_seconds = 0"),
    ("--checkpoint-every-strain", "-1", "checkpoint_every_strain = -1"),
])
def test_scene_and_run_values_out_of_range(option, value, message, capsys, tmp_path):
    """Criterion: each out-of-range or malformed value gives exit 2 and one
    line naming the value; nothing is written."""
    status, _, err = run_main(RUN_ARGS + [option, value, "--out", str(tmp_path / "run.nc")],
                              capsys)
    assert_one_line_error(status, err, message)
    assert snapshot(tmp_path) == {}


# ----------------------------------------------------------------------------
# Files for --init-from and checkpoints
# ----------------------------------------------------------------------------

@pytest.mark.parametrize("kind, message", [
    ("truncated", "cannot read"), ("empty", "cannot read"), ("text", "cannot read"),
    ("folder", "no such file"), ("foreign", "holds no final configuration"),
    ("wrong shape", "final_vel has shape"), ("bad shear rate", "is not a shear rate"),
    ("NaN position", "final_pos contains NaN"),
])
def test_bad_init_from_file(runs, kind, message, capsys, tmp_path):
    """Criterion: ``engine run --init-from`` a bad run file gives exit 2 and
    one line naming the file and the problem; no output, checkpoint or
    temporary file appears."""
    bad = make_bad_file(kind, tmp_path, runs["sphere"])
    before = snapshot(tmp_path)
    status, _, err = run_main(RUN_ARGS + ["--init-from", str(bad), "--out",
                                          str(tmp_path / "run.nc")], capsys)
    assert_one_line_error(status, err, bad.name, message)
    assert snapshot(tmp_path) == before


def test_init_from_a_run_of_another_shape(runs, capsys, tmp_path):
    """Criterion: a spheroid scene started from a sphere run (no
    orientations) and a sphere scene from a spheroid run are refused with one
    line naming the file."""
    args = [a if a != "1" else "1.5" for a in RUN_ARGS]     # --alpha 1.5
    status, _, err = run_main(args + ["--init-from", str(runs["sphere"]), "--out",
                                      str(tmp_path / "a.nc")], capsys)
    assert_one_line_error(status, err, runs["sphere"].name, "alpha")
    status, _, err = run_main(RUN_ARGS + ["--init-from", str(runs["spheroid"]), "--out",
                                          str(tmp_path / "b.nc")], capsys)
    assert_one_line_error(status, err, runs["spheroid"].name, "alpha")
    assert snapshot(tmp_path) == {}


@pytest.mark.parametrize("kind, message", [
    ("npy", "is not a checkpoint"), ("text", "is not a checkpoint"),
    ("foreign", "is not a checkpoint"), ("empty", "unreadable"), ("folder", "unreadable"),
    ("npz without metadata", "no metadata"), ("npz with foreign metadata", "format"),
])
def test_foreign_file_as_checkpoint(runs, kind, message, capsys, tmp_path):
    """Criterion: a file that is not a checkpoint of this run, found at the
    checkpoint path, gives exit 2 and one line naming it (and --restart); it
    is left as it was and no output is written."""
    bad = make_bad_file(kind, tmp_path, runs["sphere"])
    before = snapshot(tmp_path)
    status, _, err = run_main(RUN_ARGS + ["--checkpoint", str(bad), "--out",
                                          str(tmp_path / "run.nc")], capsys)
    assert_one_line_error(status, err, bad.name, message, "--restart")
    assert snapshot(tmp_path) == before


def test_failed_restart_damages_nothing(runs, capsys, tmp_path):
    """Criterion: ``--restart`` of a complete run with a bad ``--init-from``
    fails with one line and leaves the existing output and checkpoint
    untouched (nothing is removed before the new start is known good)."""
    out = tmp_path / "run.nc"
    out.write_bytes(runs["sphere"].read_bytes())
    checkpoint = run.default_checkpoint_path(out)
    checkpoint.write_bytes(b"PK\x03\x04 an older checkpoint")
    bad = make_bad_file("truncated", tmp_path, runs["sphere"])
    before = snapshot(tmp_path)
    status, _, err = run_main(RUN_ARGS + ["--restart", "--init-from", str(bad), "--out",
                                          str(out)], capsys)
    assert_one_line_error(status, err, bad.name)
    assert snapshot(tmp_path) == before


# ----------------------------------------------------------------------------
# Analysis steps and figures
# ----------------------------------------------------------------------------

def call(main, args, capsys):
    """``main(args)`` of a command line: ``(status, stdout, stderr)``."""
    try:
        status = main(args)
    except SystemExit as exit_:
        status = exit_.code
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.fixture
def aggregate(runs, tmp_path, capsys):
    """An existing aggregate of the two runs, ``tmp_path/runs.nc``."""
    out = tmp_path / "runs.nc"
    status, _, err = call(analysis_main, ["aggregate", str(out), str(runs["sphere"]),
                                          str(runs["spheroid"])], capsys)
    assert status == 0, err
    return out


@pytest.mark.parametrize("kind, message", [
    ("missing", "is missing"), ("truncated", "cannot be read"), ("empty", "cannot be read"),
    ("text", "cannot be read"), ("folder", "is a folder"),
    ("foreign", "has no attribute alpha"),
])
def test_aggregate_with_a_bad_or_missing_run(runs, aggregate, kind, message, capsys,
                                            tmp_path):
    """Criterion: ``analysis aggregate`` over a run list with one missing,
    unreadable or foreign file gives exit 2 and one line naming that file;
    the existing aggregate is neither overwritten nor truncated."""
    bad = tmp_path / "gone.nc" if kind == "missing" else make_bad_file(kind, tmp_path,
                                                                      runs["sphere"])
    before = snapshot(tmp_path)
    status, _, err = call(analysis_main, ["aggregate", str(aggregate), str(runs["sphere"]),
                                          str(bad)], capsys)
    assert_one_line_error(status, err, bad.name, message)
    assert snapshot(tmp_path) == before


def test_aggregate_into_a_missing_folder(runs, capsys, tmp_path):
    """Criterion: an output in a folder that does not exist gives one line
    naming it, and no file appears anywhere."""
    out = tmp_path / "nowhere" / "runs.nc"
    status, _, err = call(analysis_main, ["aggregate", str(out), str(runs["sphere"])], capsys)
    assert_one_line_error(status, err, out, "does not exist")
    assert snapshot(tmp_path) == {}


@pytest.mark.parametrize("kind, message", [
    ("missing", "is missing"), ("truncated", "cannot be read"),
    ("foreign", "is not a set of runs"), ("run file", "is not a set of runs"),
])
def test_extrapolate_from_a_bad_aggregate(runs, aggregate, kind, message, capsys, tmp_path):
    """Criterion: ``analysis extrapolate`` from a missing, unreadable or
    foreign file (a single run file included) gives one line naming it; an
    existing output is left as it was."""
    if kind == "missing":
        bad = tmp_path / "gone.nc"
    elif kind == "run file":
        bad = runs["sphere"]
    else:
        bad = make_bad_file(kind, tmp_path, runs["sphere"])
    out = tmp_path / "extrapolations.nc"
    out.write_bytes(b"an earlier result")
    before = snapshot(tmp_path)
    status, _, err = call(analysis_main, ["extrapolate", str(bad), str(out)], capsys)
    assert_one_line_error(status, err, bad.name, message)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("args, message", [
    (["phi-j", "--alpha", "1.5", "--configured-json", "{bad", "--out", "{out}"],
     "--configured-json"),
    (["phi-j", "--alpha", "1.5", "--configured-json", '{"1.5": "high"}', "--out", "{out}"],
     "--configured-json"),
    (["phi-j", "--alpha", "wide", "--out", "{out}", "{run}"], "--alpha 'wide'"),
    (["phi-j", "--alpha", "1.5", "--out", "{out}", "{foreign}"], "foreign.nc"),
    (["merge-phi-j", "{out}", "{foreign}"], "foreign.nc is not a phi_J file"),
    (["merge-phi-j", "{out}", "{truncated}"], "truncated.nc cannot be read"),
])
def test_phi_j_steps_with_bad_input(runs, args, message, capsys, tmp_path):
    """Criterion: the phi_J steps refuse malformed options and foreign or
    unreadable files with one line naming them; the output is not written."""
    names = {"out": str(tmp_path / "phi_J.nc"), "run": str(runs["sphere"]),
             "foreign": str(make_bad_file("foreign", tmp_path, runs["sphere"])),
             "truncated": str(make_bad_file("truncated", tmp_path, runs["sphere"]))}
    before = snapshot(tmp_path)
    # placeholders "{name}" stand for files made here (JSON arguments stay as they are)
    args = [names.get(a.strip("{}"), a) if a.startswith("{") else a for a in args]
    status, _, err = call(analysis_main, args, capsys)
    assert_one_line_error(status, err, message)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("kind", ["foreign", "run file", "truncated"])
def test_figure_from_foreign_datasets(runs, aggregate, kind, capsys, tmp_path):
    """Criterion: ``python -m figures`` on datasets that are not the
    figure's (a foreign file, a single run file) or unreadable gives exit 2
    and one line naming the file; no figure file is written."""
    bad = runs["sphere"] if kind == "run file" else make_bad_file(kind, tmp_path,
                                                                  runs["sphere"])
    before = snapshot(tmp_path)
    status, _, err = call(figures_main, ["fig4", "--runs", str(bad), "--extrapolations",
                                         str(aggregate), "--pdf", str(tmp_path / "f.pdf"),
                                         "--png", str(tmp_path / "f.png")], capsys)
    assert_one_line_error(status, err, bad.name if kind != "truncated" else "truncated.nc")
    assert snapshot(tmp_path) == before


# ----------------------------------------------------------------------------
# config.yaml
# ----------------------------------------------------------------------------

@pytest.mark.parametrize("old, new, where", [
    ("    dt: 0.1\n", "    dt: -0.1\n", "scales.smoke.dt"),
    ("    integrator: heun\n", "    integrator: rk4\n", "scales.smoke.integrator"),
    ("    phis: [0.62, 0.648, 0.652]\n", "    phis: [0.62, 1.2]\n", "scales.smoke.phis.1"),
    ("    gammadots: [1.0e-2, 2.0e-2, 5.0e-2, 1.0e-1]\n", "    gammadots: []\n",
     "scales.smoke.gammadots"),
    ("    chain_init: true\n", "    chain_init: true\n    colour: red\n", "scales.smoke"),
])
@pytest.mark.slow
def test_malformed_config_value(old, new, where, tmp_path):
    """Criterion: a config file with a malformed value stops the workflow
    (dry run) with exactly one line on stderr, ``error: config: KEY: ...``,
    naming the key and the config file; no traceback."""
    text = (REPO / "config.yaml").read_text()
    assert old in text
    config = tmp_path / "bad.yaml"
    config.write_text(text.replace(old, new, 1))
    out = snakemake("-n", "--cores", "1", "--configfile", str(config), "--config",
                    "scale=smoke", cwd=tmp_path)
    assert out.returncode != 0
    errors = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(errors) == 1, out.stderr
    assert errors[0].startswith(f"error: config: {where}: ") and str(config) in errors[0], \
        errors[0]
    record("bad input: one-line errors", "longest message (characters)", len(errors[0]))
