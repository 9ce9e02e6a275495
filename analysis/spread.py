"""The error check: the spread of K seeds against the errors each run
reports (docs/errors.md; ``python -m analysis error-check``).

For one scene run as ``K`` independent replicas with means ``x_k`` and
reported errors ``s_k``, an honest error says how far one run's mean lies
from the truth, so the spread of the means and the typical error agree:

    ratio = S / median_k s_k,      S^2 = sum_k (x_k - mean x)^2 / (K - 1).     (R1)

For normal means with honest errors ``ratio`` is about 1; its own relative
uncertainty (that of a standard deviation of ``K`` values, the scatter of
the median of the ``s_k`` neglected) is

    err(ratio) / ratio = 1 / sqrt(2 (K - 1))                                   (R2)

(0.18 for K = 16). The ratio is computed for two errors of the same runs:
``blocking``, the engine's error stored in the run file
(timeseries/errors.py), and ``gamma``, the Gamma-method error recomputed from
the run's stored series (analysis/errors.py). ``reliable`` counts the
replicas whose Gamma-method error is flagged reliable.

The ensemble error of replicas (analysis/replicas.py) is checked on the
same runs by splitting each scene's replicas into two halves (even and odd
replica indices) and comparing the halves' ensemble means,

    z = (x_even - x_odd) / sqrt(err_even^2 + err_odd^2),                      (R3)

``|z| <= 1`` in 68 % and ``|z| <= 2`` in 95 % of the rows for honest
errors (``halves``).

A trend that every seed shares (a warm-up too short for an observable)
inflates each run's error without spreading the means, so it pulls the
ratio below 1; the table shows it as ``drift``, the mean over the replicas
of ``d_k = F(second half of run k) - F(first half)`` over its standard
error,

    drift = mean_k d_k / (std_k d_k / sqrt(K)),                               (R4)

beyond about 3 a trend, not noise.
"""
import math

import numpy as np

from . import aggregate as aggregation
from .errors import run_estimates
from .observables import QUANTITIES, scene_of

#: The observables of the check (issue #29's six): name -> label.
OBSERVABLES = {"p": "p", "v_over_w": "v/w", "W": "W", "wz_over_gammadot": "-wz/gammadot",
               "frac_T": "frac_T", "frac_R": "frac_R"}
#: The errors compared, in the order of the table's columns.
ESTIMATORS = ("blocking", "gamma")
#: The band issue #29 asks the ratio to fall in.
BAND = (0.8, 1.25)


def ratio(values, errors):
    """``(ratio, its error)`` of eqs. (R1), (R2); NaN with fewer than 3 values
    or no finite error."""
    values = np.asarray(values, dtype=float)
    errors = np.asarray(errors, dtype=float)
    ok = np.isfinite(values) & np.isfinite(errors)
    K = int(ok.sum())
    if K < 3:
        return math.nan, math.nan
    typical = float(np.median(errors[ok]))
    if typical <= 0:
        return math.nan, math.nan
    value = float(np.std(values[ok], ddof=1)) / typical
    return value, value / math.sqrt(2.0 * (K - 1))


def half_difference(ds, name):
    """``F(second half) - F(first half)`` of the production of one run
    (``F`` the function of ``analysis.observables.QUANTITIES``)."""
    needs, function = QUANTITIES[name]
    g, n = scene_of(ds)
    series = {k: np.asarray(ds[f"{k}_series"].values, dtype=float) for k in needs}
    half = next(iter(series.values())).shape[0] // 2
    with np.errstate(divide="ignore", invalid="ignore"):
        first = function({k: v[:half].mean(axis=0) for k, v in series.items()}, g, n)
        second = function({k: v[half:].mean(axis=0) for k, v in series.items()}, g, n)
    return float(second - first)


def drift(differences):
    """Eq. (R4) of the half differences of K replicas (NaN below 3)."""
    d = np.asarray(differences, dtype=float)
    d = d[np.isfinite(d)]
    if d.shape[0] < 3 or np.std(d, ddof=1) == 0:
        return math.nan
    return float(d.mean() / (np.std(d, ddof=1) / math.sqrt(d.shape[0])))


def spread_table(paths):
    """Rows, one per scene and observable, of the spread of the scene's
    replicas against their errors: ``alpha, phi, gammadot, N, observable, K,
    mean, spread, blocking_err, gamma_err`` (medians over the replicas),
    ``ratio_blocking, ratio_blocking_err, ratio_gamma, ratio_gamma_err``,
    ``reliable`` (replicas with a reliable Gamma-method error),
    ``tau_int`` (median, in samples) and ``drift`` (eq. (R4)). Scenes with fewer than 3 replicas are
    refused (ValueError, one line)."""
    import pandas as pd

    runs = [(aggregation.open_dataset(p, "error-check: run file"), str(p))
            for p in dict.fromkeys(str(p) for p in paths)]
    rows = []
    for group in aggregation.replica_groups(runs):
        first = group[0][0]
        scene = {key: float(first.attrs[key]) for key in ("alpha", "phi", "gammadot")}
        if len(group) < 3:
            described = ", ".join(f"{k} {v:g}" for k, v in scene.items())
            raise ValueError(f"error-check: the scene {described} has {len(group)} run(s); "
                             "the spread needs at least 3 replicas")
        estimates = [run_estimates(ds) for ds, _ in group]
        for name, label in OBSERVABLES.items():
            if not all(name in e for e in estimates):
                continue
            values = np.array([e[name]["value"] for e in estimates])
            errors = {"blocking": np.array([float(ds[f"{name}_err"].values) for ds, _ in group]),
                      "gamma": np.array([e[name]["error"] for e in estimates])}
            row = {**scene, "N": int(first.attrs["N"]), "observable": label, "K": len(group),
                   "mean": float(values.mean()), "spread": float(np.std(values, ddof=1))}
            for how in ESTIMATORS:
                row[f"{how}_err"] = float(np.median(errors[how]))
                row[f"ratio_{how}"], row[f"ratio_{how}_err"] = ratio(values, errors[how])
            row["reliable"] = int(sum(e[name]["reliable"] for e in estimates))
            row["tau_int"] = float(np.median([e[name]["tau_int"] for e in estimates]))
            row["drift"] = drift([half_difference(ds, name) for ds, _ in group])
            rows.append(row)
    return pd.DataFrame(rows)


def halves(paths):
    """``{"gamma": zs, "blocking": zs}``: eq. (R3) for every scene with at
    least 4 replicas and observable, with the ensemble of the recomputed
    errors and of the engine's (``analysis.aggregate``)."""
    runs = [(aggregation.reestimated(aggregation.open_dataset(p, "error-check: run file")),
             str(p)) for p in dict.fromkeys(str(p) for p in paths)]
    found = {"gamma": [], "blocking": []}
    for group in aggregation.replica_groups(runs):
        if len(group) < 4:
            continue
        parts = [group[0::2], group[1::2]]
        for name in OBSERVABLES:
            if not all(name in ds and np.isfinite(float(ds[name].values)) for ds, _ in group):
                continue
            gamma = [aggregation.ensemble_of(part, name) for part in parts]
            blocking = [(gamma[k][0], aggregation.blocking_error_of(part, name))
                        for k, part in enumerate(parts)]
            for how, pair in (("gamma", gamma), ("blocking", blocking)):
                found[how].append((pair[0][0] - pair[1][0]) / math.hypot(pair[0][1],
                                                                         pair[1][1]))
    return {how: np.array(z) for how, z in found.items()}


def halves_text(zs):
    """One line per estimator of ``halves``."""
    lines = []
    for how, z in zs.items():
        if not len(z):
            continue
        z = np.abs(z)
        lines.append(f"- {how}: {len(z)} rows, |z| <= 1 in {np.mean(z <= 1):.2f}, |z| <= 2 in "
                     f"{np.mean(z <= 2):.2f} (honest errors: 0.68, 0.95)")
    return lines


def _flag(value, error):
    """``*`` where the ratio is outside BAND by more than its error."""
    low, high = BAND
    return "*" if (value + error < low or value - error > high) else ""


def spread_markdown(rows, command="", split=None):
    """The table of ``spread_table`` as markdown, with the lines of
    ``halves_text(split)`` where given."""
    lines = ["# Spread of seeds against reported errors", "",
             "Per scene, K independent replicas; ratio = std of the K means over the median "
             "reported error (docs/errors.md, eq. (R1)), with its error 1/sqrt(2(K-1)). "
             "blocking: the engine's error in the run file; gamma: the Gamma-method error "
             "recomputed from the stored series. reliable: replicas whose gamma error is "
             f"flagged reliable. * marks a ratio outside {BAND[0]}-{BAND[1]} by more than its "
             "error. drift: the mean change from the first to the second half of the runs "
             "over its standard error (eq. (R4)).", "",
             "| alpha | phi | gammadot | N | observable | K | ratio blocking | ratio gamma | "
             "reliable | tau_int | drift |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows.itertuples():
        lines.append(
            f"| {r.alpha:g} | {r.phi:g} | {r.gammadot:g} | {r.N} | {r.observable} | {r.K} | "
            f"{r.ratio_blocking:.2f} ± {r.ratio_blocking_err:.2f}"
            f"{_flag(r.ratio_blocking, r.ratio_blocking_err)} | "
            f"{r.ratio_gamma:.2f} ± {r.ratio_gamma_err:.2f}{_flag(r.ratio_gamma, r.ratio_gamma_err)}"
            f" | {r.reliable}/{r.K} | {r.tau_int:.1f} | {r.drift:+.1f} |")
    if len(rows):
        lines += ["", "Median ratio over all rows: blocking "
                  f"{np.median(rows['ratio_blocking']):.2f}, gamma "
                  f"{np.median(rows['ratio_gamma']):.2f}."]
    if split:
        lines += ["", "Ensemble errors, each scene's replicas split into two halves (eq. (R3) "
                  "of analysis/spread.py):", ""] + halves_text(split)
    if command:
        lines += ["", f"Made by: `{command}`"]
    return "\n".join(lines) + "\n"


def write_table(rows, csv, nc, md, command="", split=None):
    """The table as CSV, netCDF (along ``row``) and markdown (with the
    halves' lines of ``split``)."""
    import xarray as xr

    rows.to_csv(csv, index=False)
    ds = xr.Dataset.from_dataframe(rows.rename_axis("row"))
    ds["observable"] = ds["observable"].astype(str)
    ds.attrs["title"] = "shearjam: spread of seeds against reported errors (docs/errors.md)"
    aggregation.write(ds, nc, command)
    with open(md, "w") as handle:
        handle.write(spread_markdown(rows, command, split))
