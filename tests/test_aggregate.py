"""The set of runs (``analysis.aggregate``): a table in memory, a grid on disk
that ``xarray`` can select by scene, CF ``units``/``long_name`` on its
coordinates and ``source``/``history`` on every file written."""
import math
import sys

import numpy as np
import pytest
import xarray as xr

from analysis.__main__ import main as analysis_main
from analysis.aggregate import (COORDINATE_ATTRIBUTES, SCENE_COORDINATES, AggregationError,
                                aggregate, command_line, open_runs, select, stamp,
                                write_runs)
from engine.output import build_dataset

#: (alpha, phi, gammadot, mu, N) of the fake runs; p = a known function of them.
SCENES = [(1.02, 0.652, 1e-4, math.inf, 256), (1.02, 0.652, 1e-3, math.inf, 256),
          (1.5, 0.695, 1e-3, math.inf, 256), (1.5, 0.695, 1e-3, 0.1, 512)]


def pressure(alpha, phi, gammadot, mu, N):
    return alpha + 10 * phi + math.log10(gammadot) + (0 if math.isinf(mu) else 100) + N / 1e4


def fake_run(path, scene, seed=1, shift=0.0):
    """A run file as the engine writes it (``engine.output.build_dataset``),
    with one summary value (``pressure`` + ``shift``, error 0.01 from blocks
    of 4 of 100 samples) and no time series."""
    attrs = dict(zip(SCENE_COORDINATES, scene))
    attrs.update(seed=seed, code_version="test", numba_version="x", wall_time=1.5,
                 samples=100, created="2026-12-15T00:00:00+00:00",
                 command="python -m engine run test")
    final = {"pos": np.zeros((2, 3)), "vel": np.zeros((2, 3)), "omega": np.zeros((2, 3)),
             "quat": np.zeros((0, 4)), "offset": 0.0, "strain": 1.0}
    ds = build_dataset({"p": (pressure(*scene) + shift, 0.01, 4, True)}, {"p": ("k_e d_s^-3", "pressure")},
                       {}, {}, np.zeros(0), final, attrs)
    ds.to_netcdf(path, engine="netcdf4")
    return str(path)


@pytest.fixture
def run_files(tmp_path):
    return [fake_run(tmp_path / f"run{k}.nc", scene) for k, scene in enumerate(SCENES)]


def test_run_files_carry_cf_source_and_history(run_files):
    with xr.open_dataset(run_files[0], engine="netcdf4") as ds:
        assert ds.attrs["source"].startswith("shearjam engine test (numba x)")
        assert ds.attrs["history"] == "2026-12-15T00:00:00+00:00: python -m engine run test"


def test_runs_file_is_selectable_by_scene(run_files, tmp_path):
    path = tmp_path / "runs.nc"
    write_runs(aggregate(run_files), path, command="python -m analysis aggregate runs.nc")
    with xr.open_dataset(path, engine="netcdf4") as grid:
        assert tuple(grid["p"].dims) == SCENE_COORDINATES
        for scene in SCENES:
            cell = grid.sel(dict(zip(SCENE_COORDINATES, scene)))
            assert float(cell["p"]) == pressure(*scene)
            assert float(cell["seed"]) == 1 and str(cell["code_version"].values) == "test"
        empty = grid.sel(alpha=1.02, phi=0.695, gammadot=1e-3, mu=0.1, N=512)
        assert np.isnan(float(empty["p"])) and str(empty["source_file"].values) == ""
        for key in SCENE_COORDINATES:
            assert grid[key].attrs["units"] == COORDINATE_ATTRIBUTES[key]["units"]
            assert grid[key].attrs["long_name"] == COORDINATE_ATTRIBUTES[key]["long_name"]
        assert grid["p"].attrs["units"] == "k_e d_s^-3"
        assert grid["wall_time"].attrs["units"] == "s"
        assert grid.attrs["source"].startswith("shearjam ")
        assert grid.attrs["history"].endswith(": python -m analysis aggregate runs.nc")


def test_table_round_trips_through_the_grid(run_files, tmp_path):
    table = aggregate(run_files)
    path = tmp_path / "runs.nc"
    write_runs(table, path)
    again = open_runs(path)
    assert again.sizes["run"] == len(SCENES)
    assert again["N"].dtype == np.int64
    for scene in SCENES:
        a = select(table, **dict(zip(SCENE_COORDINATES, scene)))
        b = select(again, **dict(zip(SCENE_COORDINATES, scene)))
        assert a.sizes["run"] == b.sizes["run"] == 1
        for name in ("p", "p_err", "wall_time", "seed"):
            assert float(a[name].values[0]) == float(b[name].values[0]), name
        assert str(a["source_file"].values[0]) == str(b["source_file"].values[0])


def test_two_runs_of_one_scene_and_seed_are_refused(run_files, tmp_path):
    twin = fake_run(tmp_path / "twin.nc", SCENES[1], seed=1)
    with pytest.raises(AggregationError, match="run1.nc and .*twin.nc are runs of the same "
                                               "scene .* with the same seed"):
        aggregate(run_files + [twin])


def test_replicas_of_a_scene_become_their_ensemble(run_files, tmp_path):
    """Runs of one scene with other seeds are replicas: one entry, the
    ensemble mean with the pooled error (analysis/replicas.py), each
    replica's value along ``replica``, their cost added up."""
    from analysis import replicas

    extra = [fake_run(tmp_path / f"replica{seed}.nc", SCENES[1], seed=seed, shift=shift)
             for seed, shift in ((3, 0.01), (2, -0.01))]
    table = aggregate(run_files + extra)
    assert table.sizes["run"] == len(SCENES) and table.sizes["replica"] == 3
    cell = select(table, **dict(zip(SCENE_COORDINATES, SCENES[1])))
    base = pressure(*SCENES[1])
    expected = replicas.ensemble([base, base - 0.01, base + 0.01], [0.01] * 3, [25] * 3)
    assert expected[2] == "pooled"
    assert float(cell["p"].values[0]) == pytest.approx(base)
    assert float(cell["p_err"].values[0]) == pytest.approx(expected[1])
    assert list(cell["p_replicas"].values[0]) == pytest.approx([base, base - 0.01, base + 0.01])
    assert int(cell["replicas"].values[0]) == 3 and float(cell["wall_time"].values[0]) == 4.5
    assert float(cell["seed"].values[0]) == 1
    assert str(cell["source_file"].values[0]).split("; ")[1].endswith("replica2.nc")
    single = select(table, **dict(zip(SCENE_COORDINATES, SCENES[0])))
    assert int(single["replicas"].values[0]) == 1 and np.isnan(single["p_replicas"].values[0, 1])
    path = tmp_path / "runs.nc"
    write_runs(table, path)
    with xr.open_dataset(path, engine="netcdf4") as grid:
        assert grid["p_replicas"].dims == (*SCENE_COORDINATES, "replica")
        assert grid["p"].dims == SCENE_COORDINATES
    again = select(open_runs(path), **dict(zip(SCENE_COORDINATES, SCENES[1])))
    assert float(again["p_err"].values[0]) == float(cell["p_err"].values[0])


def test_a_set_without_replicas_has_no_replica_dimension(run_files):
    table = aggregate(run_files)
    assert "replica" not in table.dims and "replicas" not in table and "p_replicas" not in table


def test_command_line_names_the_program_and_shortens_long_lists(monkeypatch):
    monkeypatch.setattr(sys, "argv", ["/x/analysis/__main__.py", "aggregate", "out.nc"])
    assert command_line() == "python -m analysis aggregate out.nc"
    monkeypatch.setattr(sys, "argv", ["/usr/bin/snakemake", "--cores", "2"])
    assert command_line() == "snakemake --cores 2"
    words = ["python -m analysis", "aggregate", "out.nc"] + [f"run{k}.nc" for k in range(20)]
    assert command_line(words).endswith("run8.nc ... (11 more arguments)")


def test_history_is_appended(run_files):
    ds = stamp(stamp(aggregate(run_files), "first step"), "second step")
    first, second = ds.attrs["history"].split("\n")
    assert first.endswith(": first step") and second.endswith(": second step")


def test_extrapolations_and_phi_j_carry_history(run_files, tmp_path, capsys):
    runs = tmp_path / "runs.nc"
    assert analysis_main(["aggregate", str(runs), *run_files]) in (0, None)
    out = tmp_path / "ex.nc"
    assert analysis_main(["extrapolate", str(runs), str(out)]) in (0, None)
    with xr.open_dataset(out, engine="netcdf4") as ex:
        assert "extrapolate" in ex.attrs["history"] and ex.attrs["source"]


def test_not_a_set_of_runs(run_files, tmp_path):
    with pytest.raises(AggregationError, match="run0.nc is not a set of runs"):
        open_runs(run_files[0])
