"""All runs of a set into one dataset, and the files the analysis writes.

Each run file (``engine.output``) holds scalar summary values ``Q`` with
errors ``Q_err`` and global attributes with its scene and provenance. The
runs of a set are held two ways:

* **in memory, a table along ``run``** (``aggregate``, ``open_runs``): every
  summary value, its error and the per-run provenance (code version, numba
  version, wall time, steps, speed, whether resumed, seed, the file it came
  from) are variables along ``run``; the scene parameters ``alpha, phi,
  gammadot, mu, N`` are coordinates along ``run`` (pick runs with ``select``);
* **on disk, a grid** (``write_runs``, the layout of ``runs.nc`` and the
  figures' ``figN-runs.nc``): the same variables over the dimensions
  ``alpha, phi, gammadot, mu, N``, NaN (or an empty string) where that scene
  was not run, so that ``xr.open_dataset("runs.nc").sel(alpha=1.02,
  phi=0.652)`` works without this package. A cell was run when its
  ``source_file`` is not empty. ``open_runs`` turns the grid back into the
  table, in the order of the grid.

Runs whose summary lacks a variable (a group that was not measured) get NaN
there. Runs of the same scene with different seeds are independent replicas:
the table holds their ensemble (``aggregate``; analysis/replicas.py), with
each replica's values along a further dimension ``replica``. Two run files of
the same scene and seed are an error. Every file written here carries the CF attributes ``source``
(what made it) and ``history`` (when, and the command), ``stamp``.
"""
import datetime
import os
import sys
from pathlib import Path

import numpy as np

from . import replicas

SCENE_COORDINATES = ("alpha", "phi", "gammadot", "mu", "N")
#: CF ``units`` and ``long_name`` of the scene coordinates (docs/model.md, section 2).
COORDINATE_ATTRIBUTES = {
    "alpha": {"units": "1", "long_name": "aspect ratio a/b of the spheroids"},
    "phi": {"units": "1", "long_name": "packing fraction"},
    "gammadot": {"units": "t0^-1", "long_name": "shear rate"},
    "mu": {"units": "1", "long_name": "cap on the tangential dissipative force relative "
                                      "to the elastic one (inf: no cap)"},
    "N": {"units": "1", "long_name": "number of particles"},
}
#: Per-run provenance kept from each run file's attributes: name -> (units, long_name).
PROVENANCE = {
    "code_version": ("", "code version of the engine that made the run"),
    "numba_version": ("", "numba version of the run"),
    "wall_time": ("s", "wall time of the run"),
    "steps": ("1", "time steps of the run"),
    "particle_steps_per_second": ("s^-1", "speed of the run"),
    "resumed": ("1", "1 if the run was resumed from a checkpoint"),
    "init_from": ("", "run file the run started from (empty: a fresh start)"),
    "seed": ("1", "seed of the random initial state"),
    "dt": ("t0", "time step"),
    "integrator": ("", "time integrator"),
    "contact_tolerance": ("1", "tolerance of the contact solver on lambda"),
    "warmup_strain": ("1", "strain discarded as warm-up"),
    "production_strain": ("1", "strain over which the summary values are averaged"),
    "warmup_reason": ("", "why the warm-up ended (runs with --warmup auto; empty: a "
                          "fixed warm-up)"),
    "stop_reason": ("", "why the production ended (runs with --target; empty: a fixed "
                        "strain)"),
}
#: The table's variable naming the run file of each run; on the grid, empty
#: where a scene was not run.
SOURCE_FILE = "source_file"


class AggregationError(ValueError):
    """A run file is missing or unreadable (one-line message naming it)."""


def open_dataset(path, what="aggregate: run file"):
    """A netCDF file, loaded and closed; ``AggregationError`` (one line,
    naming ``what`` and the file) if it is missing or unreadable."""
    import xarray as xr

    path = Path(path)
    if path.is_dir():
        raise AggregationError(f"{what} {path} is a folder, not a netCDF file")
    if not path.is_file():
        raise AggregationError(f"{what} {path} is missing")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.load()
    except Exception as error:  # netCDF4 raises several kinds
        message = " ".join(str(error).split()) or type(error).__name__
        raise AggregationError(f"{what} {path} cannot be read: {message}") from None


def summary_names(ds):
    """Names of the scalar summary values of one run (those with an
    ``_err`` companion)."""
    return [name for name, var in ds.data_vars.items()
            if var.ndim == 0 and f"{name}_err" in ds.data_vars]


def aggregate(paths):
    """The run files ``paths`` as one table (an ``xarray.Dataset`` along
    ``run``), one entry per scene. Independent replicas of a scene (runs of
    the same scene with different seeds) become one entry: their ensemble
    mean and its error (``analysis.replicas``), with each replica's value and
    own error as ``Q_replicas`` and ``Q_err_replicas`` along ``replica`` (in
    the order of their seeds), their count as ``replicas``, the wall time and
    steps of all of them, and the run files joined by "; "."""
    import xarray as xr

    runs = [(reestimated(open_dataset(path)), str(path))
            for path in dict.fromkeys(str(p) for p in paths)]
    names, meta = [], {}
    for ds, _ in runs:
        for name in summary_names(ds):
            if name not in meta:
                names.append(name)
                meta[name] = dict(ds[name].attrs)
                meta[f"{name}_err"] = dict(ds[f"{name}_err"].attrs)
    for key in SCENE_COORDINATES:
        missing = next((p for ds, p in runs if key not in ds.attrs), None)
        if missing is not None:
            raise AggregationError(f"aggregate: {missing} has no attribute {key}")
    groups = replica_groups(runs)
    most = max(len(group) for group in groups)
    variables = {}
    for name in names:
        estimates = [ensemble_of(group, name) for group in groups]
        variables[name] = xr.Variable(("run",), np.array([e[0] for e in estimates]),
                                      {k: v for k, v in meta[name].items()
                                       if k not in RUN_ERROR_ATTRIBUTES})
        variables[f"{name}_err"] = xr.Variable(("run",), np.array([e[1] for e in estimates]),
                                               meta[f"{name}_err"])
        variables[f"{name}_reliable"] = xr.Variable(
            ("run",), np.array([e[2] for e in estimates], dtype=float),
            {"long_name": f"1 where the error of {name} is reliable (docs/errors.md: a single "
                          "run's by its error of the error, an ensemble's by its degrees of "
                          "freedom)"})
        variables[f"{name}_err_blocking"] = xr.Variable(
            ("run",), np.array([blocking_error_of(group, name) for group in groups]),
            {"long_name": f"the engine's blocking error of {name} as the run file holds it "
                          "(timeseries/errors.py; of a scene with replicas: their ensemble "
                          "from these errors)"})
        if most > 1:
            for key, what in ((name, "value"), (f"{name}_err", "own error")):
                table = np.full((len(groups), most), np.nan)
                for row, group in enumerate(groups):
                    table[row, :len(group)] = [_scalar(ds, key) for ds, _ in group]
                variables[f"{key}_replicas"] = xr.Variable(
                    ("run", "replica"), table,
                    {"long_name": f"{what} of {name} in each replica (in the order of their "
                                  "seeds)"})
    first = [group[0][0] for group in groups]
    coords = {key: xr.Variable(("run",), np.array([ds.attrs[key] for ds in first],
                                                  dtype=np.int64 if key == "N" else float),
                               COORDINATE_ATTRIBUTES[key])
              for key in SCENE_COORDINATES}
    for key, (units, long_name) in PROVENANCE.items():
        values = [_provenance(group, key) for group in groups]
        attrs = {"long_name": long_name, **({"units": units} if units else {})}
        if all(isinstance(v, (int, float, np.number)) for v in values):
            variables[key] = xr.Variable(("run",), np.array(values, dtype=float), attrs)
        else:
            variables[key] = xr.Variable(("run",), np.array([str(v) for v in values],
                                                            dtype=object), attrs)
    variables[SOURCE_FILE] = xr.Variable(
        ("run",), np.array(["; ".join(p for _, p in group) for group in groups], dtype=object),
        {"long_name": "run file the values come from (the replicas' files, joined by '; ')"})
    if most > 1:
        variables[REPLICAS] = xr.Variable(("run",), np.array([len(g) for g in groups]),
                                          {"long_name": "independent replicas averaged"})
    out = xr.Dataset(variables, coords=coords)
    out.attrs["title"] = "shearjam: summary values of all runs of a set"
    out.attrs["runs"] = len(runs)
    return out


#: The table's variable counting the replicas of each scene (only in a set
#: with replicas).
REPLICAS = "replicas"
#: Provenance that adds up over the replicas of a scene (the ensemble's cost).
SUMMED_PROVENANCE = ("wall_time", "steps")


def _scalar(ds, key):
    return float(ds[key].values) if key in ds else np.nan


def replica_groups(runs):
    """The runs grouped by scene, each group in the order of its seeds;
    ``AggregationError`` for two runs of one scene with the same seed."""
    groups = {}
    for ds, path in runs:
        scene = tuple(float(ds.attrs[key]) for key in SCENE_COORDINATES)
        groups.setdefault(scene, []).append((ds, path))
    for scene, group in groups.items():
        group.sort(key=lambda run: float(run[0].attrs.get("seed", 0)))
        seeds = [run[0].attrs.get("seed") for run in group]
        for k in range(1, len(group)):
            if seeds[k] == seeds[k - 1]:
                described = ", ".join(f"{key} {value:g}" for key, value in
                                      zip(SCENE_COORDINATES, scene))
                raise AggregationError(
                    f"aggregate: {group[k - 1][1]} and {group[k][1]} are runs of the same "
                    f"scene ({described}) with the same seed; a set holds one run per scene "
                    "and seed")
    return list(groups.values())


#: Attributes of a run's summary value that describe its own error analysis
#: (not carried to the table, which holds ``<name>_reliable``).
RUN_ERROR_ATTRIBUTES = ("block_size", "error_reliable", "error_dof", "error_method")
#: The engine's error of a value, kept beside the re-estimated one.
BLOCKING_SUFFIX = "_err_blocking"


def reestimated(ds):
    """A run file with the errors of its summary values recomputed from its
    stored series by the Gamma method (analysis/errors.py): ``<name>_err``
    replaced, the engine's own error kept as ``<name>_err_blocking``, and on
    ``<name>`` the attributes ``error_method`` ("gamma"), ``error_dof`` and
    ``error_reliable`` of the new error. A value without series (or a file
    without any) keeps the engine's error and flag (``error_method``
    "blocking", ``error_dof`` its blocks less one)."""
    from .errors import run_estimates

    estimates = run_estimates(ds) if "strain" in ds.dims else {}
    ds = ds.copy()
    for name in summary_names(ds):
        old = ds[f"{name}_err"]
        ds[f"{name}{BLOCKING_SUFFIX}"] = old.copy()
        attrs = dict(ds[name].attrs)
        if name in estimates:
            e = estimates[name]
            ds[f"{name}_err"] = old.copy(data=np.float64(e["error"]))
            ds[f"{name}_err"].attrs["long_name"] = (
                f"statistical error of {name} (Gamma method with an automatic window, "
                "recomputed from the series: analysis/errors.py)")
            attrs.update(error_method="gamma", error_dof=float(e["dof"]),
                         error_reliable=int(e["reliable"]))
        else:
            blocks = int(ds.attrs.get("samples", 0)) // max(1, int(attrs.get("block_size", 1)))
            attrs.update(error_method="blocking", error_dof=float(max(blocks - 1, 0)),
                         error_reliable=int(attrs.get("error_reliable", 0)))
        ds[name].attrs = attrs
    return ds


def ensemble_of(group, name, suffix="_err"):
    """``(value, error, reliable)`` of summary ``name`` over a scene's
    replicas, from their errors ``name + suffix``. One run: its own error and
    flag. Replicas (analysis/replicas.py): own errors are pooled with the
    spread only where every one of them is reliable (an unreliable own error
    is not trusted: the spread alone gives the error, with Student's t); the
    ensemble is reliable where its degrees of freedom (``K - 1`` from the
    spread, plus the replicas' own where pooled) make the relative error of
    the error ``1 / sqrt(2 dof)`` at most ``errors.RELATIVE_PRECISION``."""
    from .errors import RELATIVE_PRECISION

    def attr(ds, key, default):
        return ds[name].attrs.get(key, default) if name in ds else default

    if len(group) == 1:
        ds = group[0][0]
        return _scalar(ds, name), _scalar(ds, f"{name}{suffix}"), int(attr(ds, "error_reliable", 0))
    # The own errors' degrees of freedom plus one: the "blocks" of
    # replicas.ensemble; none (the spread alone) where any is unreliable.
    trusted = all(int(attr(ds, "error_reliable", 0)) for ds, _ in group)
    blocks = [float(attr(ds, "error_dof", 0.0)) + 1.0 if trusted else 0.0 for ds, _ in group]
    mean, error, how = replicas.ensemble([_scalar(ds, name) for ds, _ in group],
                                         [_scalar(ds, f"{name}{suffix}") for ds, _ in group],
                                         blocks)
    values = [_scalar(ds, name) for ds, _ in group]
    dof = sum(np.isfinite(values)) - 1
    if how == "pooled":
        dof += sum(b - 1 for b in blocks)
    reliable = dof > 0 and 1.0 / np.sqrt(2.0 * dof) <= RELATIVE_PRECISION
    return mean, error, int(reliable)


def blocking_error_of(group, name):
    """The error of ``name`` from the engine's blocking errors alone (one
    run: its own; replicas: their ensemble with those errors)."""
    if len(group) == 1:
        return _scalar(group[0][0], f"{name}{BLOCKING_SUFFIX}")
    blocks = [int(ds.attrs.get("samples", 0)) // max(1, int(ds[name].attrs.get("block_size", 1)))
              if name in ds else 0 for ds, _ in group]
    return replicas.ensemble([_scalar(ds, name) for ds, _ in group],
                             [_scalar(ds, f"{name}{BLOCKING_SUFFIX}") for ds, _ in group],
                             blocks)[1]


def _provenance(group, key):
    values = [ds.attrs.get(key, "") for ds, _ in group]
    if key in SUMMED_PROVENANCE and len(group) > 1 and all(
            isinstance(v, (int, float, np.number)) for v in values):
        return sum(values)
    return values[0]


def gridded(table):
    """The table of runs on the grid ``alpha, phi, gammadot, mu, N``: the
    layout of ``runs.nc`` (NaN, or an empty string, where a scene was not run)."""
    if SOURCE_FILE not in table:
        raise AggregationError(f"a table of runs needs the variable {SOURCE_FILE} (the run "
                               "file of each run): make it with analysis.aggregate.aggregate")
    grid = _unstack(table)
    grid.attrs = dict(table.attrs)
    return grid


def _unstack(table):
    grid = table.set_index(run=list(SCENE_COORDINATES)).unstack("run")
    grid = grid.transpose(*SCENE_COORDINATES, ...)   # the replica dimension last
    for name, var in grid.data_vars.items():
        if var.dtype == object:  # strings: '' rather than NaN in the empty cells
            grid[name] = var.fillna("")
    for key in SCENE_COORDINATES:
        grid[key].attrs.update(COORDINATE_ATTRIBUTES[key])
    return grid


def runs_table(grid):
    """The runs of a gridded set (``gridded``, ``runs.nc``) as a table along
    ``run``, one entry per cell that was run, in the order of the grid."""
    flat = grid.stack(run=list(SCENE_COORDINATES))
    ran = np.array([bool(name) for name in flat[SOURCE_FILE].values])
    flat = flat.isel(run=np.flatnonzero(ran)).reset_index("run")
    flat = flat.set_coords(list(SCENE_COORDINATES))
    for key in SCENE_COORDINATES:
        flat[key].attrs = dict(COORDINATE_ATTRIBUTES[key])
    flat["N"] = flat["N"].astype(np.int64)
    return flat


def open_runs(path, what="runs file"):
    """The set of runs in ``path`` (written by ``write_runs``) as a table
    along ``run``; ``AggregationError`` if it is not such a set."""
    grid = open_dataset(path, what)
    missing = [key for key in (*SCENE_COORDINATES, SOURCE_FILE) if key not in grid.variables]
    if missing or any(key not in grid.dims for key in SCENE_COORDINATES):
        raise AggregationError(f"{what} {path} is not a set of runs (no grid over "
                               f"{', '.join(SCENE_COORDINATES)} with {SOURCE_FILE}): make it "
                               f"with python -m analysis aggregate")
    return runs_table(grid)


def select(ds, **scene):
    """The runs of the table ``ds`` that match the given scene values (floats
    compared to 1e-9 relative), sorted by shear rate."""
    mask = np.ones(ds.sizes["run"], dtype=bool)
    for key, value in scene.items():
        coordinate = ds[key].values
        if np.isinf(value):
            mask &= np.isinf(coordinate)
        else:
            mask &= np.isclose(coordinate, value, rtol=1e-9, atol=0)
    picked = ds.isel(run=np.flatnonzero(mask))
    return picked.sortby("gammadot")


def stamp(ds, command):
    """Set the CF attributes ``source`` (this package and its version) and
    append to ``history`` the UTC time and ``command`` (what made ``ds``)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        package = version("shearjam")
    except PackageNotFoundError:
        package = "unknown"
    ds.attrs["source"] = f"shearjam {package} analysis, from run files of the shearjam engine"
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    entry = f"{now}: {command}"
    previous = ds.attrs.get("history", "")
    ds.attrs["history"] = f"{previous}\n{entry}" if previous else entry
    return ds


def write(ds, path, command=None):
    """Write ``ds`` atomically (temporary name, then rename), stamped with
    ``command`` (default: this process's command line)."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise AggregationError(f"cannot write {path}: folder {folder} does not exist")
    ds = stamp(ds.copy(), command or command_line())
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        # Compressed: the grid of a scale is mostly empty cells (NaN).
        encoding = {name: {"zlib": True, "complevel": 4} for name, var in ds.data_vars.items()
                    if var.dtype.kind in "fiu" and var.ndim > 0}
        ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        os.replace(tmp, path)
    except OSError as error:
        raise AggregationError(f"cannot write {path}: {error.strerror or error}") from None
    finally:
        if tmp.exists():  # a failed write leaves no partial file behind
            tmp.unlink()


def write_runs(table, path, command=None):
    """Write a table of runs (``aggregate``) as its grid (``gridded``)."""
    write(gridded(table), path, command)


def command_line(words=None, most=12):
    """``words`` (default: this process's command line) as one string, a
    long list of input files shortened: an aggregate of the paper scale
    names thousands of run files."""
    if words is None:
        program = Path(sys.argv[0]) if sys.argv and sys.argv[0] else Path("python")
        # python -m PACKAGE runs PACKAGE/__main__.py
        name = (f"python -m {program.parent.name}" if program.name == "__main__.py"
                else program.name)
        words = [name, *sys.argv[1:]]
    words = list(words)
    if len(words) > most:
        words = words[:most] + [f"... ({len(words) - most} more arguments)"]
    return " ".join(words)


def to_grid(ds):
    """The numeric summary values of a table of runs on the grid over
    ``alpha, phi, gammadot, mu, N``, for fits along ``gammadot``."""
    numeric = [name for name, var in ds.data_vars.items()
               if var.dtype.kind == "f" and name not in PROVENANCE and "replica" not in var.dims]
    return _unstack(ds[numeric])
