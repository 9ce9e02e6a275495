"""All runs of a set into one dataset.

Each run file (``engine.output``) holds scalar summary values ``Q`` with
errors ``Q_err`` and global attributes with its scene and provenance. The
aggregate stacks them along a dimension ``run``:

* every summary value and its error is a variable along ``run``;
* the scene parameters ``alpha, phi, gammadot, mu, N`` are coordinates along
  ``run`` (select with ``ds.where(...)`` or ``select``);
* per-run provenance (code version, numba version, wall time, steps, speed,
  whether resumed, the file it came from) is kept as variables along
  ``run``, so runs from different code versions combine without conflicts.

Runs whose summary lacks a variable (a group that was not measured) get NaN
there.
"""
from pathlib import Path

import numpy as np

SCENE_COORDINATES = ("alpha", "phi", "gammadot", "mu", "N")
PROVENANCE = ("code_version", "numba_version", "wall_time", "steps",
              "particle_steps_per_second", "resumed", "init_from", "seed", "dt",
              "integrator", "contact_tolerance", "warmup_strain", "production_strain")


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


def _open(path):
    return open_dataset(path)


def summary_names(ds):
    """Names of the scalar summary values of one run (those with an
    ``_err`` companion)."""
    return [name for name, var in ds.data_vars.items()
            if var.ndim == 0 and f"{name}_err" in ds.data_vars]


def aggregate(paths):
    """Stack the run files ``paths`` into one ``xarray.Dataset`` along ``run``."""
    import xarray as xr

    runs = [(_open(path), str(path)) for path in dict.fromkeys(str(p) for p in paths)]
    names, meta = [], {}
    for ds, _ in runs:
        for name in summary_names(ds):
            if name not in meta:
                names.append(name)
                meta[name] = dict(ds[name].attrs)
                meta[f"{name}_err"] = dict(ds[f"{name}_err"].attrs)
    variables = {}
    for name in names:
        for key in (name, f"{name}_err"):
            values = [float(ds[key].values) if key in ds else np.nan for ds, _ in runs]
            variables[key] = xr.Variable(("run",), np.array(values), meta[key])
    coords = {}
    for key in SCENE_COORDINATES:
        try:
            values = [ds.attrs[key] for ds, _ in runs]
        except KeyError:
            missing = next(p for ds, p in runs if key not in ds.attrs)
            raise AggregationError(f"aggregate: {missing} has no attribute {key}") from None
        coords[key] = ("run", np.array(values, dtype=np.int64 if key == "N" else float))
    for key in PROVENANCE:
        values = [ds.attrs.get(key, "") for ds, _ in runs]
        if all(isinstance(v, (int, float, np.number)) for v in values):
            variables[key] = xr.Variable(("run",), np.array(values, dtype=float))
        else:
            variables[key] = xr.Variable(("run",), np.array([str(v) for v in values],
                                                            dtype=object))
    variables["source_file"] = xr.Variable(("run",), np.array([p for _, p in runs],
                                                             dtype=object))
    out = xr.Dataset(variables, coords=coords)
    out.attrs["title"] = "shearjam: summary values of all runs of a set"
    out.attrs["runs"] = len(runs)
    return out


def select(ds, **scene):
    """The runs of ``ds`` that match the given scene values (floats compared
    to 1e-9 relative), sorted by shear rate."""
    mask = np.ones(ds.sizes["run"], dtype=bool)
    for key, value in scene.items():
        coordinate = ds[key].values
        if np.isinf(value):
            mask &= np.isinf(coordinate)
        else:
            mask &= np.isclose(coordinate, value, rtol=1e-9, atol=0)
    picked = ds.isel(run=np.flatnonzero(mask))
    return picked.sortby("gammadot")


def write(ds, path):
    """Write atomically (temporary name, then rename)."""
    import os

    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise AggregationError(f"cannot write {path}: folder {folder} does not exist")
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    except OSError as error:
        raise AggregationError(f"cannot write {path}: {error.strerror or error}") from None
    finally:
        if tmp.exists():  # a failed write leaves no partial file behind
            tmp.unlink()


def to_grid(ds):
    """The runs on a grid over ``alpha, phi, gammadot, mu, N`` (NaN where a
    combination was not run), for fits along ``gammadot``. Provenance
    variables are dropped."""
    numeric = [name for name, var in ds.data_vars.items()
               if var.dtype.kind == "f" and name not in PROVENANCE]
    indexed = ds[numeric].set_index(run=list(SCENE_COORDINATES))
    return indexed.unstack("run")
