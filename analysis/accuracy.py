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

For a scale's plan (``python -m analysis error-per-strain``,
``workflow/error_per_strain.yaml``), ``error_per_strain_document`` pools
many run files: per observable the one-run error at strain 1, its ``N``
scaling, and the strain by which a run's error is reliable (a run never
stops on an unreliable error); ``ErrorModel.expected_strain`` turns those
into the production strain targets are expected to need
(docs/stopping.md, "Expected strains").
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


# --------------------------------------------------------------------------
# the measured error per strain of a scale's observables, and what a target
# is expected to need (workflow/error_per_strain.yaml, `snakemake estimate`)

#: Summary values that are the mean of one scalar series times a constant:
#: their blocking error becomes reliable when that series' does, so the
#: strain it takes is measured on prefixes of the series.
ONE_SERIES = {"wz_over_gammadot": "wz", "p": "p", "sigma": "sigma", "eta": "sigma",
              "power_in": "power_in"}
#: Prefix lengths (in samples) tried for the reliability strain: every this many.
RELIABILITY_STEP = 10


def reliable_strain(x, strain_per_sample, step=RELIABILITY_STEP):
    """The shortest prefix of ``x`` (a multiple of ``step`` samples) whose
    blocking error is reliable (the block-length criterion of
    ``timeseries.errors``), as a strain; ``None`` if not even the whole
    series is."""
    from timeseries.errors import optimal_block_size

    x = np.asarray(x, dtype=np.float64)
    for count in range(step, x.shape[0] + 1, step):
        if optimal_block_size(x[:count])[1]:
            return count * strain_per_sample
    return None


def _scene(ds):
    a = ds.attrs
    return (round(float(a["alpha"]), 4), round(float(a["phi"]), 4),
            float(f"{float(a['gammadot']):.3g}"), float(a["mu"]), int(a["N"]))


def error_rows(paths):
    """One row per run and summary observable (dicts): the scene, the value,
    ``c`` (the file's error times sqrt of its production strain: the error
    of a production strain of 1) and, for ``ONE_SERIES`` observables, the
    strain at which the error became reliable (``None``: not within the
    run, whose production strain is then a lower bound)."""
    from .aggregate import open_dataset

    rows = []
    for path in paths:
        ds = open_dataset(path, "error per strain: run file")
        if "strain" not in ds.dims:
            raise ValueError(f"error per strain: {path} is not a run file (no strain series)")
        alpha, phi, gammadot, mu, N = _scene(ds)
        per_sample = _strain_per_sample(ds)
        found = run_accuracy(ds, fractions=())
        for (kind, name), e in found.items():
            if kind != "summary" or not math.isfinite(e.constant):
                continue
            series = ONE_SERIES.get(name)
            values = (ds[f"{series}_series"].values
                      if series is not None and f"{series}_series" in ds else None)
            strain_ok = reliable_strain(values, per_sample) if values is not None else None
            half = (error_per_strain(values, per_sample, (0.5,)) if values is not None
                    else None)
            rows.append({"run": str(path), "alpha": alpha, "phi": phi, "gammadot": gammadot,
                         "mu": mu, "N": N, "observable": name, "value": e.value,
                         "c": e.constant, "production_strain": e.strain,
                         "one_series": series is not None, "reliable_strain": strain_ok,
                         "half_to_whole": (half.prefixes[0.5] / half.constant
                                           if half is not None and half.constant > 0
                                           else None)})
    return rows


def _N_exponent(rows):
    """``b`` of ``c ~ N^-b`` (mean and standard error over the scenes run at
    two or more N: the slope of log c against log N of each), and the count."""
    by_scene = {}
    for row in rows:
        key = (row["alpha"], row["phi"], row["gammadot"], row["mu"])
        by_scene.setdefault(key, {})[row["N"]] = row["c"]
    slopes = []
    for sizes in by_scene.values():
        if len(sizes) >= 2 and all(c > 0 for c in sizes.values()):
            logN = np.log(sorted(sizes))
            logc = np.log([sizes[n] for n in sorted(sizes)])
            slopes.append(-np.polyfit(logN, logc, 1)[0])
    if not slopes:
        return math.nan, math.nan, 0
    slopes = np.asarray(slopes)
    spread = slopes.std(ddof=1) / math.sqrt(slopes.size) if slopes.size > 1 else math.nan
    return float(slopes.mean()), float(spread), int(slopes.size)


def error_per_strain_document(paths, reference_N, max_rate, command):
    """The measured error per strain of every summary observable (a dict for
    YAML; docs/stopping.md, "Expected strains"): the exponent of its N
    scaling from every scene run at several N; at the rates of the study
    (``gammadot <= max_rate``) the one-run error at strain 1 (``sigma_1``,
    absolute and relative to the value) per N and scaled to
    ``reference_N``; for the observables of one series the median ratio of
    the first half's ``c`` to the whole run's (``half_to_whole``: 1 where
    ``err ~ 1/sqrt(S)`` holds) and, per shear rate, the median strain by
    which the error is reliable (``_reliability_by_rate``)."""
    rows = error_rows(paths)
    if not rows:
        raise ValueError("error per strain: no summary values in the run files")
    observables = {}
    for name in sorted({r["observable"] for r in rows}):
        mine = [r for r in rows if r["observable"] == name]
        b, b_err, pairs = _N_exponent(mine)
        slow = [r for r in mine if r["gammadot"] <= max_rate * (1 + 1e-9)]
        if not slow or not math.isfinite(b):
            continue
        scaled = [r["c"] * (r["N"] / reference_N) ** b for r in slow]
        scaled_rel = [r["c"] * (r["N"] / reference_N) ** b / abs(r["value"])
                      for r in slow if r["value"] != 0.0]
        by_N = {}
        for N in sorted({r["N"] for r in slow}):
            at = [r for r in slow if r["N"] == N]
            by_N[int(N)] = {"runs": len(at),
                            "sigma_1": _sig(np.median([r["c"] for r in at])),
                            "sigma_1_relative": _sig(np.median(
                                [r["c"] / abs(r["value"]) for r in at if r["value"] != 0.0]))}
        entry = {"N_exponent": _sig(b), "N_exponent_err": _sig(b_err), "N_scenes": pairs,
                 "runs": len(slow), "sigma_1": _sig(np.median(scaled)),
                 "sigma_1_relative": _sig(np.median(scaled_rel)),
                 "sigma_1_range": [_sig(np.min(scaled)), _sig(np.max(scaled))],
                 "by_N": by_N}
        if mine[0]["one_series"]:
            # c of the first half over c of the whole: 1 where err ~ 1/sqrt(S)
            # holds, below 1 where the correlations are not yet resolved.
            ratios = [r["half_to_whole"] for r in slow if r["half_to_whole"] is not None]
            entry["half_to_whole"] = _sig(np.median(ratios)) if ratios else None
            entry["reliable_strain"] = _reliability_by_rate(mine)
        else:
            entry["reliable_strain"] = None
        observables[name] = entry
    return {"command": command, "reference_N": int(reference_N), "max_rate": float(max_rate),
            "production_strain": _sig(np.median([r["production_strain"] for r in rows])),
            "run_files": len(set(r["run"] for r in rows)), "observables": observables}


def _reliability_by_rate(rows):
    """Per shear rate (every N together: the strain a blocking error needs
    is set by the correlation strain, not by N): the runs, the fraction
    whose error became reliable within the run, and the median strain by
    which it did, a run that never did counting with its whole production
    strain (so the median is a lower bound where the fraction is below 1/2)."""
    table = {}
    for rate in sorted({r["gammadot"] for r in rows}):
        at = [r for r in rows if r["gammadot"] == rate]
        strains = [r["reliable_strain"] if r["reliable_strain"] is not None
                   else r["production_strain"] for r in at]
        reached = sum(r["reliable_strain"] is not None for r in at)
        table[float(rate)] = {"runs": len(at), "reliable_fraction": _sig(reached / len(at)),
                              "strain": _sig(np.median(strains))}
    return table


def _sig(value, digits=3):
    """A float with ``digits`` significant digits (for a readable YAML)."""
    value = float(value)
    return float(f"{value:.{digits}g}") if math.isfinite(value) else value


@dataclasses.dataclass(frozen=True)
class ErrorModel:
    """The measured error per strain (``error_per_strain_document``) and the
    production strain a set of targets is expected to need (docs/stopping.md,
    "Expected strains")."""
    reference_N: int
    observables: dict
    source: dict = dataclasses.field(default_factory=dict)

    def entry(self, name):
        if name not in self.observables:
            raise ValueError(f"error per strain: no measured error of {name!r} (measured: "
                             f"{', '.join(sorted(self.observables))})")
        return self.observables[name]

    def sigma_1(self, name, N, relative=False):
        """The expected error of one run of strain 1 at ``N`` (absolute, or
        relative to the value): the reference-N error scaled by ``N^-b``."""
        e = self.entry(name)
        base = e["sigma_1_relative" if relative else "sigma_1"]
        return float(base) * (float(N) / self.reference_N) ** (-float(e["N_exponent"]))

    def reliable_strain(self, name, gammadot):
        """The strain by which the error of ``name`` is expected to be
        reliable at ``gammadot``: the median measured at the nearest measured
        rate (in log; the lowest below them), ``None`` where not measured."""
        table = self.entry(name).get("reliable_strain")
        if not table:
            return None
        rates = sorted(float(r) for r in table)
        nearest = min(rates, key=lambda r: (abs(math.log(r / float(gammadot))), r))
        return float(next(v for r, v in table.items() if float(r) == nearest)["strain"])

    def target_strain(self, target, N):
        """``(sigma_1(N) / target)^2``: the production strain at which the
        error of a mean reaches ``target`` (a ``timeseries.stopping.Target``)."""
        if target.relative is not None:
            return (self.sigma_1(target.name, N, relative=True) / target.relative) ** 2
        return (self.sigma_1(target.name, N) / target.error) ** 2

    def expected_strain(self, targets, N, gammadot, min_strain, max_strain, check_every=0.0):
        """The production strain a run at ``N``, ``gammadot`` with ``targets`` is expected
        to stop at: the longest of each target's ``target_strain`` and the
        strain by which its error is reliable (a run never stops on an
        unreliable error; unmeasured: ``max_strain``), within
        ``[min_strain, max_strain]``, rounded up to whole checks."""
        need = float(min_strain)
        for target in targets:
            floor = self.reliable_strain(target.name, gammadot)
            need = max(need, self.target_strain(target, N),
                       float(max_strain) if floor is None else float(floor))
        if check_every and check_every > 0:
            need = math.ceil(need / check_every - 1e-9) * check_every
        return min(float(max_strain), need)


def load_error_model(path):
    """Read ``workflow/error_per_strain.yaml`` (``error_per_strain_document``)."""
    import yaml

    try:
        with open(path) as handle:
            document = yaml.safe_load(handle)
        observables = document["observables"]
        for name, e in observables.items():
            for key in ("N_exponent", "sigma_1", "sigma_1_relative"):
                if not (isinstance(e[key], (int, float)) and math.isfinite(e[key])):
                    raise ValueError(f"{name}.{key} is not a number")
        model = ErrorModel(int(document["reference_N"]), observables,
                           {k: v for k, v in document.items() if k != "observables"})
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError,
            AttributeError) as error:
        raise ValueError(f"error per strain: cannot read {path}: {error}") from None
    return model
