"""Error per strain of the observables of run files (issue #17, point 2).

The statistical error of a time average over a production strain ``S`` falls
as ``err ~ c / sqrt(S)`` once ``S`` is much longer than the correlation
strain. ``c`` (units of the observable times strain^1/2) is what a plan needs
to size its runs: a target error ``e`` needs ``S = (c / e)^2``.

For every scalar **series** of a run file (``<name>_series`` along ``strain``)
``c`` is the blocking error of the mean (``timeseries.errors.mean_error``)
times ``sqrt(S)``, from the whole production and from its prefixes (the first
quarter and half by default). Prefix and whole agreeing is the check that
``1/sqrt(S)`` holds: a ``c`` that still grows with the length means the
correlations are not yet resolved, and the whole-run ``c`` is a lower bound
(as is every ``c`` whose error is flagged unreliable).

For every **summary** value (``<name>`` with ``<name>_err``: functions of
several averages such as ``v_over_w``; their function lives with the
engine's measurements) ``c`` is the run file's own error times ``sqrt(S)``,
with the file's ``error_reliable`` flag; prefixes would need the function,
so for a summary that is one series over a constant (``wz_over_gammadot =
<wz>/gammadot``) read the series' prefix check.

The production strain of ``k`` samples is ``k`` times the run's
``sample_interval``.
"""
import dataclasses
import math

import numpy as np

from timeseries.errors import mean_error

#: Prefixes (fractions of the production) whose ``c`` checks the scaling.
PREFIX_FRACTIONS = (0.25, 0.5)


@dataclasses.dataclass(frozen=True)
class ErrorPerStrain:
    """``c`` of one observable: ``constant`` from the whole production (its
    ``value``, ``error`` over ``strain``, and whether the error is
    ``reliable``), and ``prefixes``: ``{fraction: c}`` of its prefixes."""
    value: float
    error: float
    strain: float
    constant: float
    reliable: bool
    prefixes: dict

    def strain_for(self, target):
        """Production strain for the error ``target`` allows at this value
        (a ``timeseries.stopping.Target``): ``(c / e)^2``."""
        allowed = target.bound(self.value)
        return (self.constant / allowed) ** 2 if allowed > 0.0 else math.inf


def error_per_strain(x, strain_per_sample, fractions=PREFIX_FRACTIONS):
    """``ErrorPerStrain`` of the mean of the 1-d series ``x`` sampled every
    ``strain_per_sample`` of strain (module docstring)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 or x.shape[0] < 2:
        raise ValueError("error per strain needs a 1-d series of at least two samples")
    if not (math.isfinite(strain_per_sample) and strain_per_sample > 0.0):
        raise ValueError(f"strain per sample must be positive, got {strain_per_sample}")
    value, error, _, reliable = mean_error(x)
    strain = x.shape[0] * strain_per_sample
    prefixes = {}
    for fraction in fractions:
        if not 0.0 < fraction < 1.0:
            raise ValueError(f"prefix fractions must lie in (0, 1), got {fraction}")
        count = int(fraction * x.shape[0])
        prefix_error = mean_error(x[:count])[1] if count >= 2 else math.nan
        prefixes[float(fraction)] = float(prefix_error * math.sqrt(count * strain_per_sample))
    return ErrorPerStrain(float(value), float(error), strain, float(error * math.sqrt(strain)),
                          bool(reliable), prefixes)


def _strain_per_sample(ds):
    if "sample_interval" in ds.attrs:
        return float(ds.attrs["sample_interval"])
    strain = np.asarray(ds["strain"].values, dtype=np.float64)
    if strain.shape[0] < 2:
        raise ValueError("a run file without sample_interval needs two samples or more")
    return float(np.median(np.diff(strain)))


def run_accuracy(ds, fractions=PREFIX_FRACTIONS):
    """``{(kind, name): ErrorPerStrain}`` of one run dataset, ``kind`` being
    ``"series"`` (scalar time series, with prefixes) or ``"summary"`` (the
    file's errors, no prefixes)."""
    per_sample = _strain_per_sample(ds)
    out = {}
    for name, var in ds.data_vars.items():
        if name.endswith("_series") and var.dims == ("strain",):
            out[("series", name[:-len("_series")])] = error_per_strain(
                var.values, per_sample, fractions)
    samples = int(ds.sizes.get("strain", 0))
    strain = samples * per_sample
    for name, var in ds.data_vars.items():
        if var.dims == () and f"{name}_err" in ds and not name.endswith("_err"):
            error = float(ds[f"{name}_err"].values)
            out[("summary", name)] = ErrorPerStrain(
                float(var.values), error, strain, error * math.sqrt(strain),
                bool(int(var.attrs.get("error_reliable", 1))), {})
    return out


def accuracy_table(paths, targets=(), fractions=PREFIX_FRACTIONS):
    """One row per run file and observable (a pandas DataFrame): the value,
    error, production strain, ``c``, the prefix ``c``s (``c_<fraction>``),
    ``reliable``, and for each target of that observable the strain it
    needs (``strain_for_target``, with the ``target_error``)."""
    import pandas as pd

    from .aggregate import open_dataset

    by_name = {t.name: t for t in targets}
    rows = []
    for path in paths:
        ds = open_dataset(path, "accuracy: run file")
        if "strain" not in ds.dims:
            raise ValueError(f"accuracy: {path} is not a run file (no strain series)")
        for (kind, name), found in run_accuracy(ds, fractions).items():
            row = {"run": str(path), "kind": kind, "observable": name,
                   "value": found.value, "error": found.error,
                   "production_strain": found.strain, "c": found.constant,
                   "reliable": found.reliable}
            row.update({f"c_{fraction:g}": c for fraction, c in found.prefixes.items()})
            if name in by_name:
                row["target_error"] = by_name[name].bound(found.value)
                row["strain_for_target"] = found.strain_for(by_name[name])
            rows.append(row)
    return pd.DataFrame(rows)


def parse_target(text):
    """``NAME=ERROR`` (absolute) or ``NAME=PERCENT%`` (relative) as a
    ``timeseries.stopping.Target``."""
    from timeseries.stopping import Target

    name, sep, spec = text.partition("=")
    if not sep or not name or not spec:
        raise ValueError(f"accuracy: target {text!r} is not NAME=ERROR or NAME=PERCENT%")
    try:
        if spec.endswith("%"):
            return Target(name, relative=float(spec[:-1]) / 100.0)
        return Target(name, error=float(spec))
    except ValueError as error:
        raise ValueError(f"accuracy: target {text!r}: {error}") from None
