"""The ensemble of K independent replicas of one scene: its mean and the
error of that mean (docs/model.md, "Replicas").

Replica k reports a mean ``x_k`` over its production with its own error
``s_k`` (at aggregation the Gamma-method error recomputed from its series,
analysis/errors.py, with ``n_k - 1`` degrees of freedom; for a run without
series the engine's blocking over ``n_k`` blocks, timeseries/errors.py). The replicas
have equal strains, so the ensemble mean is the plain mean

    x = (1/K) sum_k x_k.

The variance ``sigma^2`` of one replica's mean is estimated twice: from the
spread of the replicas, ``S^2 = sum_k (x_k - x)^2 / (K - 1)`` with ``K - 1``
degrees of freedom, and from their own errors, ``s^2 = mean_k s_k^2`` with
``nu = sum_k (n_k - 1)`` (each blocking error is a batch-means variance over
``n_k`` blocks). Where the two agree (``S^2 / s^2`` below the 95 % point of
the F distribution with ``K - 1, nu`` degrees of freedom) they are pooled,

    sigma^2 = ((K - 1) S^2 + nu s^2) / (K - 1 + nu),

and the error of ``x`` is ``t(K - 1 + nu) sigma / sqrt(K)``, with ``t(d)``
the 84.13 % point of Student's t with ``d`` degrees of freedom (so that
``x +- error`` covers the true mean 68.27 % of the time, as one standard
error of a normal variable does). Where the spread is significantly larger
than the own errors say, the own errors are not trusted (they are known to
run small near phi_J at small N: issue #29) and the spread alone gives
``t(K - 1) S / sqrt(K)``. A single replica keeps its own error.

Tests: tests/test_replicas.py (coverage on synthetic AR(1) series of known
mean for K = 2 .. 16, and for replicas whose own errors are too small).
"""
import math

import numpy as np

#: The one-sided probability of one standard error of a normal variable.
ONE_SIGMA = 0.5 * (1.0 + math.erf(1.0 / math.sqrt(2.0)))
#: The spread is taken to disagree with the own errors above this quantile
#: of the F distribution.
AGREEMENT_QUANTILE = 0.95


def student_t_one_sigma(dof):
    """The 84.13 % point of Student's t with ``dof`` degrees of freedom
    (1.837 for 1, 1.000 in the limit)."""
    from scipy import stats

    return float(stats.t.ppf(ONE_SIGMA, dof)) if np.isfinite(dof) else 1.0


def ensemble(values, errors, blocks):
    """``(mean, error, how)`` of replicas with means ``values``, own errors
    ``errors`` and blocks ``blocks`` of their error analysis (module
    docstring): ``n_k``, an own error's degrees of freedom plus one (the
    blocks of a blocking error; ``n / (2W + 1) + 1`` of a Gamma-method error,
    analysis/errors.py eq. (E6); fractional values are taken as they are). ``how``: ``"own"`` (one replica), ``"pooled"`` or
    ``"spread"``. Replicas whose value is NaN are left out; with none left the
    result is NaN."""
    from scipy import stats

    values = np.asarray(values, dtype=float)
    errors = np.asarray(errors, dtype=float)
    blocks = np.asarray(blocks, dtype=float)
    ok = np.isfinite(values)
    values, errors, blocks = values[ok], errors[ok], blocks[ok]
    K = values.shape[0]
    if K == 0:
        return math.nan, math.nan, "none"
    mean = float(values.mean())
    if K == 1:
        return mean, float(errors[0]), "own"
    spread2 = float(values.var(ddof=1))
    usable = np.isfinite(errors) & (blocks >= 2)
    own2 = float(np.mean(errors[usable] ** 2)) if usable.all() else math.nan
    nu = float(np.sum(blocks[usable] - 1)) if usable.all() else 0.0
    agree = (np.isfinite(own2) and own2 > 0
             and spread2 / own2 <= stats.f.ppf(AGREEMENT_QUANTILE, K - 1, nu))
    if agree:
        pooled2 = ((K - 1) * spread2 + nu * own2) / (K - 1 + nu)
        return mean, student_t_one_sigma(K - 1 + nu) * math.sqrt(pooled2 / K), "pooled"
    return mean, student_t_one_sigma(K - 1) * math.sqrt(spread2 / K), "spread"


# --------------------------------------------------------------------------
# the replicas check: N_large against K replicas of N on the same scenes

#: What the check compares (fig 11's observables and the pressure), with the
#: sign fig 11c draws: name -> (sign, label).
CHECK_OBSERVABLES = {"wz_over_gammadot": (-1.0, "-wz/gammadot"), "v_over_w": (1.0, "v/w"),
                     "W": (1.0, "W"), "p": (1.0, "p")}
#: A difference beyond this many combined errors is a disagreement.
CHECK_SIGMAS = 2.0


def check_table(table, N_large, N):
    """Rows comparing each scene's run at ``N_large`` with the ensemble of
    its replicas at ``N`` (a table of runs, ``analysis.aggregate.aggregate``):
    ``alpha, phi, gammadot, observable, large, large_err, ensemble,
    ensemble_err, replicas, z, verdict``; ``z`` is the difference over the
    combined error, ``verdict`` "agrees" within CHECK_SIGMAS of it, else
    "differs" ("missing" where either side has no value)."""
    import pandas as pd

    rows = []
    scenes = sorted({(float(a), float(p), float(g)) for a, p, g in zip(
        table["alpha"].values, table["phi"].values, table["gammadot"].values)})
    for alpha, phi, gammadot in scenes:
        cells = {}
        for size in (N_large, N):
            mask = ((np.isclose(table["alpha"].values, alpha))
                    & (np.isclose(table["phi"].values, phi))
                    & (np.isclose(table["gammadot"].values, gammadot, rtol=1e-9, atol=0))
                    & (table["N"].values == size))
            cells[size] = np.flatnonzero(mask)
        if not (len(cells[N_large]) and len(cells[N])):
            continue
        large, small = int(cells[N_large][0]), int(cells[N][0])
        count = int(table["replicas"].values[small]) if "replicas" in table else 1
        for name, (sign, label) in CHECK_OBSERVABLES.items():
            if name not in table:
                continue
            a, ea = sign * float(table[name].values[large]), float(table[f"{name}_err"].values[large])
            b, eb = sign * float(table[name].values[small]), float(table[f"{name}_err"].values[small])
            combined = math.hypot(ea, eb)
            z = (a - b) / combined if combined > 0 else math.nan
            verdict = ("missing" if not np.isfinite(z) else
                       "agrees" if abs(z) <= CHECK_SIGMAS else "differs")
            rows.append({"alpha": alpha, "phi": phi, "gammadot": gammadot, "observable": label,
                         "large": a, "large_err": ea, "ensemble": b, "ensemble_err": eb,
                         "replicas": count, "z": z, "verdict": verdict})
    return pd.DataFrame(rows)


def check_markdown(rows, N_large, N, command=""):
    """The check's table as markdown, with a summary line."""
    counts = rows["verdict"].value_counts().to_dict() if len(rows) else {}
    lines = [f"# N = {N_large} against replicas of N = {N}", "",
             f"One run of N = {N_large} particles against the ensemble of K independent "
             f"replicas of N = {N} (analysis/replicas.py) on the same scenes; z is the "
             f"difference over the combined error, 'agrees' within {CHECK_SIGMAS:g} of it.",
             "", "| alpha | phi | gammadot | observable | N_large | replicas of N | K | z | "
             "verdict |", "|---|---|---|---|---|---|---|---|---|"]
    for row in rows.itertuples():
        lines.append(f"| {row.alpha:g} | {row.phi:g} | {row.gammadot:g} | {row.observable} | "
                     f"{row.large:.4g} ± {row.large_err:.2g} | "
                     f"{row.ensemble:.4g} ± {row.ensemble_err:.2g} | {row.replicas} | "
                     f"{row.z:+.2f} | {row.verdict} |")
    lines += ["", "Summary: " + ", ".join(f"{counts.get(v, 0)} {v}"
                                         for v in ("agrees", "differs", "missing")) + "."]
    if command:
        lines += ["", f"Made by: `{command}`"]
    return "\n".join(lines) + "\n"
