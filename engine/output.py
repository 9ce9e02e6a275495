"""The run file: one netCDF file per completed run, through xarray.

Layout (``build_dataset`` builds it, ``write_dataset`` writes it,
``read_run`` and ``read_final_state`` read it back):

* summary variables (scalars) ``p, sigma, eta, ...`` (``engine.measure.SUMMARY``),
  each with a companion ``<name>_err`` (the statistical error, see
  ``timeseries.errors``) and the attributes ``units``, ``long_name``,
  ``block_size`` (samples per block of the error analysis) and
  ``error_reliable`` (1 when the series was long enough for the blocking
  criterion, else 0);
* time series ``<name>_series`` along the coordinate ``strain`` (the
  accumulated strain of each sample), for the quantities each summary is a
  function of (``engine.measure.SERIES``);
* the final configuration ``final_pos``, ``final_vel``, ``final_omega`` (and
  ``final_quat`` for spheroids) along ``particle``, plus ``final_offset``
  (the Lees–Edwards offset) and ``final_strain``, from which another run can
  start (``--init-from``);
* global attributes: every scene parameter under its own name, the run
  specification, code and numba versions, cost and provenance (see
  ``engine.run``), and the CF attributes ``source`` and ``history``.

Only a complete run is written, to a temporary name in the same folder and
then renamed (``os.replace``), so a file with the final name is always whole.
The engine is named explicitly (``engine="netcdf4"``).
"""
import math
import os
from pathlib import Path

import numpy as np

ENGINE = "netcdf4"


class OutputError(RuntimeError):
    """A run file cannot be written or read (one-line message)."""


def _attr_value(value):
    """netCDF attributes: numbers and strings only (booleans as 0/1, None as
    an empty string, sequences as comma-separated strings)."""
    if isinstance(value, bool):
        return int(value)
    if value is None:
        return ""
    if isinstance(value, (int, float, str, np.integer, np.floating)):
        return value
    if isinstance(value, (list, tuple)):
        return ",".join(str(v) for v in value)
    return str(value)


def build_dataset(summary, summary_meta, series, series_meta, strain, final, attrs):
    """The run as an ``xarray.Dataset``.

    ``summary``: name -> (value, error, block_size, reliable);
    ``summary_meta``: name -> (units, long_name); ``series``: name -> array
    (sample first); ``series_meta``: name -> (units, long_name); ``strain``:
    the sample strains; ``final``: dict of ``pos, vel, omega, quat, offset,
    strain``; ``attrs``: global attributes.
    """
    import xarray as xr

    variables = {}
    for name, (value, error, block_size, reliable) in summary.items():
        units, long_name = summary_meta[name]
        variables[name] = xr.Variable((), np.float64(value), {
            "units": units, "long_name": long_name, "block_size": int(block_size),
            "error_reliable": int(bool(reliable))})
        variables[f"{name}_err"] = xr.Variable((), np.float64(error), {
            "units": units, "long_name": f"statistical error of {name} (jackknife over "
                                         f"blocks of the time series)"})
    for name, values in series.items():
        values = np.asarray(values, dtype=np.float64)
        units, long_name = series_meta[name]
        if values.ndim == 1:
            dims = ("strain",)
        elif values.ndim == 2:
            dims = ("strain", "body_axis")
        else:
            dims = ("strain", "row", "col")
        variables[f"{name}_series"] = xr.Variable(dims, values, {
            "units": units, "long_name": long_name})
    variables["strain"] = xr.Variable(("strain",), np.asarray(strain, dtype=np.float64),
                                      {"units": "1", "long_name":
                                       "accumulated strain gammadot t of each sample"})
    vectors = (("final_pos", "d_s", "final positions (lab frame, consistent with "
                "final_vel; may lie up to a neighbour-list interval outside the box)"),
               ("final_vel", "d_s t0^-1", "final velocities (lab frame, affine part "
                "included)"),
               ("final_omega", "t0^-1", "final angular velocities (lab frame)"))
    for name, units, long_name in vectors:
        variables[name] = xr.Variable(("particle", "xyz"),
                                      np.asarray(final[name[6:]], dtype=np.float64),
                                      {"units": units, "long_name": long_name})
    quat = np.asarray(final["quat"], dtype=np.float64)
    if quat.size:
        variables["final_quat"] = xr.Variable(
            ("particle", "quaternion"), quat,
            {"units": "1", "long_name": "final orientations, unit quaternions (w, x, y, z) "
                                        "mapping body to lab frame"})
    variables["final_offset"] = xr.Variable((), np.float64(final["offset"]), {
        "units": "d_s", "long_name": "final Lees-Edwards offset (gammadot t L mod L)"})
    variables["final_strain"] = xr.Variable((), np.float64(final["strain"]), {
        "units": "1", "long_name": "strain of the final configuration"})
    ds = xr.Dataset(variables)
    ds.attrs = {key: _attr_value(value) for key, value in attrs.items()}
    ds.attrs.update(_cf_provenance(attrs))
    return ds


def _cf_provenance(attrs):
    """The CF attributes ``source`` (what made the file) and ``history``
    (when, and the command), from the run's own provenance attributes."""
    source = (f"shearjam engine {attrs.get('code_version', 'unknown')} (numba "
              f"{attrs.get('numba_version', 'unknown')}): zero-temperature shear of "
              "bidisperse spheroids")
    history = f"{attrs.get('created', '')}: {attrs.get('command', '') or 'engine.run.execute'}"
    return {"source": source, "history": history}


def write_dataset(path, dataset):
    """Write ``dataset`` to ``path`` atomically (temporary name, then rename)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        dataset.to_netcdf(tmp, engine=ENGINE, format="NETCDF4")
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as error:
        raise OutputError(f"cannot write {path}: {error.strerror or error}") from None
    finally:
        if tmp.exists():
            tmp.unlink()


def read_run(path):
    """The run file as an ``xarray.Dataset`` (loaded into memory, file
    closed). Raises ``OutputError`` with a one-line message."""
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise OutputError(f"cannot read {path}: no such file")
    try:
        with xr.open_dataset(path, engine=ENGINE) as ds:
            return ds.load()
    except Exception as error:  # noqa: BLE001 - any failure: unreadable file
        message = " ".join(str(error).split()) or type(error).__name__
        raise OutputError(f"cannot read {path} as a run file: {message}") from None


def read_final_state(path):
    """``(attrs, state)`` of a run file: its global attributes and its final
    configuration as a ``System`` state dict (``pos, vel, omega, quat,
    offset``; the neighbour list is rebuilt by ``System``)."""
    ds = read_run(path)
    missing = [name for name in ("final_pos", "final_vel", "final_omega",
                                 "final_offset", "final_strain") if name not in ds]
    if missing:
        raise OutputError(f"{path} holds no final configuration (missing "
                          f"{', '.join(missing)})")
    n = ds["final_pos"].shape[0]
    state = {"pos": ds["final_pos"].values.copy(), "vel": ds["final_vel"].values.copy(),
             "omega": ds["final_omega"].values.copy(),
             "quat": (ds["final_quat"].values.copy() if "final_quat" in ds
                      else np.zeros((n, 4))),
             "offset": float(ds["final_offset"].values),
             "strain": float(ds["final_strain"].values)}
    for name in ("pos", "vel", "omega", "quat"):
        if not np.all(np.isfinite(state[name])):
            raise OutputError(f"{path}: final_{name} contains NaN or Inf")
    if not math.isfinite(state["offset"]):
        raise OutputError(f"{path}: final_offset is not finite")
    return dict(ds.attrs), state
