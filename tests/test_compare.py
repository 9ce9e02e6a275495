"""The comparison with the study (analysis/compare.py, analysis/study.py):
every check kind on synthetic data with a known answer, passing and failing;
the tolerance and the verdict words; the study file's transcription and
validation; the real study file on two synthetic worlds whose verdict per
row is known (one that reproduces the study at its rates, one at the quick
scale's rates); the table; the command line."""
import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
import yaml

from analysis import compare, study
from analysis.__main__ import main as analysis_main
from analysis.aggregate import to_grid, write_runs
from analysis.fits import EXTRAPOLATED, fit_dataset

N = 1024
RATES = (1e-7, 1e-6, 1e-5, 1e-4)
ELLIPSOIDS = (1.02, 1.05, 1.1, 1.2, 1.3, 1.4, 1.5, 1.75, 2.0, 2.5)


# ---- building synthetic datasets


def runs_table(points):
    """runs.nc from ``points``: dicts of alpha, phi, gammadot, mu (default
    inf) and ``values`` {variable: (value, error)}; a variable a run lacks
    is nan there."""
    names = sorted({name for p in points for name in p["values"]})
    variables = {}
    for name in names:
        pairs = [p["values"].get(name, (math.nan, math.nan)) for p in points]
        variables[name] = ("run", [v for v, _ in pairs])
        variables[f"{name}_err"] = ("run", [e for _, e in pairs])
    coords = {key: ("run", [float(p.get(key, math.inf)) for p in points])
              for key in ("alpha", "phi", "gammadot", "mu")}
    coords["N"] = ("run", np.array([p.get("N", N) for p in points], dtype=np.int64))
    runs = xr.Dataset(variables, coords=coords)
    runs["source_file"] = ("run", np.array([f"run{k}.nc" for k in range(len(points))],
                                           dtype=object))
    return runs


def phi_J_table(values, configured=False, err=0.001, lowest=None, highest=None):
    """phi_J.nc from {alpha: phi_J}; ``lowest``/``highest`` the rates behind
    each determined value (nan: not recorded)."""
    alphas = sorted(values)
    configured = {a: (configured if isinstance(configured, bool) else a in configured)
                  for a in alphas}
    rate = {"lowest": lowest, "highest": highest}
    return xr.Dataset({
        "phi_J": ("alpha", [values[a] for a in alphas]),
        "phi_J_err": ("alpha", [math.nan if configured[a] else err for a in alphas]),
        "phi_J_used": ("alpha", [values[a] for a in alphas]),
        "configured": ("alpha", [configured[a] for a in alphas]),
        **{f"gammadot_{end}": ("alpha", [math.nan if configured[a] or r is None else r
                                         for a in alphas]) for end, r in rate.items()},
    }, coords={"alpha": alphas})


def fits_table(variable, q0s, phis, errs=0.01, converged=True):
    """extrapolations.nc holding exactly ``q0s`` {alpha: Q0} (errors
    ``errs``, a number or {alpha: err}) at ``phis`` {alpha: phi}."""
    alphas = sorted(q0s)
    phi_values = sorted(set(phis.values()))
    shape = (len(alphas), len(phi_values), 1, 1)
    parts = {k: np.full(shape, np.nan) for k in ("0", "0_err", "a", "b")}
    ok = np.zeros(shape, dtype=bool)
    for i, a in enumerate(alphas):
        j = phi_values.index(phis[a])
        parts["0"][i, j] = q0s[a]
        parts["0_err"][i, j] = errs[a] if isinstance(errs, dict) else errs
        parts["a"][i, j], parts["b"][i, j] = 1.0, 0.5
        ok[i, j] = converged
    dims = ("alpha", "phi", "mu", "N")
    data = {f"{variable}_{k}": (dims, v) for k, v in parts.items()}
    data[f"{variable}_converged"] = (dims, ok)
    return xr.Dataset(data, coords={"alpha": alphas, "phi": phi_values, "mu": [math.inf],
                                    "N": [N]})


def fitted_world(variable, q0s, errs=0.01, rates=RATES, phi=0.65, converged=True,
                 rates_of=None):
    """Runs of ``variable`` = Q0 + gammadot^0.5 at (alpha, phi) for each
    alpha of ``q0s`` at ``rates`` (``rates_of`` {alpha: rates} where an
    alpha has others), fits giving exactly ``q0s``, phi_J = phi
    (configured)."""
    rates_of = rates_of or {}
    points = [{"alpha": a, "phi": phi, "gammadot": g,
               "values": {variable: (q0s[a] + g ** 0.5, 0.01)}}
              for a in sorted(q0s) for g in rates_of.get(a, rates)]
    return (runs_table(points), fits_table(variable, q0s, {a: phi for a in q0s}, errs,
                                           converged),
            phi_J_table({a: phi for a in q0s}, configured=True))


def runs_world(points, phi_J=None):
    """Datasets of runs only (the fits a stand-in), phi_J 0.65 configured."""
    alphas = sorted({p["alpha"] for p in points})
    phi_J = phi_J or {a: 0.65 for a in alphas}
    return (runs_table(points), fits_table("dummy", {alphas[0]: 1.0}, {alphas[0]: 0.65}),
            phi_J_table(phi_J, configured=True))


def one_row(tmp_path, checks, kind="number", needs=None, name="custom"):
    """A study of one row (id X1) with ``checks``, written and loaded."""
    row = {"id": "X1", "kind": kind, "quantity": "q", "where": "w",
           "measured": {"alpha": 1.02, "phi": "phi_J", "gammadot": "extrapolated"},
           "stated": "s", "stated_in": "t", "checks": checks}
    if needs:
        row["needs"] = needs
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"study": {"N": 1024, "rates": [1e-8, 1e-4]},
                                    "rows": [row]}, allow_unicode=True))
    return study.load(path)


def run_row(tmp_path, data, checks, **kw):
    return compare.compare(one_row(tmp_path, checks, **kw), compare.Datasets(*data))[0]


def verdict_of(tmp_path, data, check, **kw):
    return run_row(tmp_path, data, [check], **kw)["verdict"]


def extrapolated(variable="W", alpha="ellipsoids", **kw):
    return {"from": "extrapolated", "variable": variable, "alpha": alpha, "phi": "phi_J", **kw}


# ---- the tolerance and the rule for one number


@pytest.mark.parametrize("study_value, err, unit", [(1.0, 0.1, 0), (-2.0, 0.03, 0),
                                                    (0.5, 0.0, 0), (0.04, 0.001, 0.01),
                                                    (0.6, 0.002, 0.1)])
def test_rule_at_its_edges(study_value, err, unit):
    """|ours - study| <= 2 err + max(5 % |study|, unit / 2): just inside
    agrees, just outside differs, on both sides."""
    tol = 2 * err + max(0.05 * abs(study_value), unit / 2)
    assert compare.tolerance(study_value, err, unit) == pytest.approx(tol)
    for side in (1, -1):
        assert compare.judge_equal(study_value + side * tol * (1 - 1e-9), err, study_value,
                                   unit) == "agrees"
        assert compare.judge_equal(study_value + side * tol * (1 + 1e-9), err, study_value,
                                   unit) == "differs"


def test_a_missing_error_is_never_taken_as_zero():
    """Inside the study's own tolerance a value agrees whatever its error;
    beyond it, with no error, nothing is decided (before: counted as 0)."""
    assert compare.judge_equal(1.04, math.nan, 1.0) == "agrees"
    assert compare.judge_equal(1.06, math.nan, 1.0) == "inconclusive"
    assert compare.judge_equal(1.06, 0.0, 1.0) == "differs"
    assert math.isnan(compare.tolerance(1.0, math.nan))


def test_half_a_unit_of_the_last_printed_digit(tmp_path):
    """0.04 as printed carries 0.005 (12.5 %): 0.0449 agrees; with the 5 %
    rule alone (0.002) it would differ; 0.0451 differs either way."""
    base = {"label": "T0", "study": 0.04, "test": "equal",
            "values": extrapolated("frac_T", alpha=1.02)}
    printed = one_row(tmp_path, [{**base, "printed": "0.04"}]).rows[0].checks[0]
    assert printed.unit == 0.01
    assert one_row(tmp_path, [{**base, "printed": "≈ 0.6", "study": 0.6}]).rows[0] \
        .checks[0].unit == 0.1
    assert one_row(tmp_path, [{**base, "printed": "2.25", "study": 2.25}]).rows[0] \
        .checks[0].unit == 0.01
    for value, with_digits, relative_only in ((0.0449, "agrees", "differs"),
                                              (0.0451, "differs", "differs")):
        data = fitted_world("frac_T", {1.02: value}, errs=1e-6)
        assert verdict_of(tmp_path, data, {**base, "printed": "0.04"}) == with_digits
        assert verdict_of(tmp_path, data, base) == relative_only


# ---- numbers


def test_equal_agrees_differs_and_is_inconclusive_without_an_error(tmp_path):
    check = {"label": "W0", "study": 2.25, "test": "equal", "values": extrapolated(alpha=1.02)}
    assert verdict_of(tmp_path, fitted_world("W", {1.02: 2.3}, errs=0.02), check) == "agrees"
    assert verdict_of(tmp_path, fitted_world("W", {1.02: 2.5}, errs=0.02), check) == "differs"
    nan = fitted_world("W", {1.02: 2.5}, errs=math.nan)
    row = run_row(tmp_path, nan, [check])
    assert row["verdict"] == "inconclusive" and "no error" in row["note"]
    assert verdict_of(tmp_path, fitted_world("W", {1.02: 2.3}, errs=math.nan),
                      check) == "agrees"


def _bound_data(value, err):
    return runs_world([{"alpha": 1.02, "phi": 0.65, "gammadot": 1e-5,
                        "values": {"W": (value, err)}}])


@pytest.mark.parametrize("test, margin, value, err, verdict", [
    ("above", "rule", 1.95, 0.01, "agrees"),       # within 5 % of the bound 2
    ("above", "rule", 1.70, 0.01, "differs"),
    ("above", "rule", 1.70, math.nan, "inconclusive"),
    ("below", "rule", 2.05, 0.01, "agrees"),
    ("below", "rule", 2.30, 0.01, "differs"),
    ("above", "significant", 2.10, 0.01, "agrees"),
    ("above", "significant", 1.90, 0.01, "differs"),
    ("above", "significant", 2.01, 0.01, "inconclusive"),
    ("above", "significant", 2.10, math.nan, "inconclusive"),
    ("below", "significant", 1.90, 0.01, "agrees"),
    ("below", "significant", 2.10, 0.01, "differs"),
    ("below", "significant", 1.99, 0.01, "inconclusive"),
])
def test_bounds(tmp_path, test, margin, value, err, verdict):
    check = {"label": "W", "study": 2.0, "test": test, "margin": margin,
             "values": {"from": "runs", "variable": "W", "alpha": 1.02, "phi": 0.65}}
    assert verdict_of(tmp_path, _bound_data(value, err), check) == verdict


@pytest.mark.parametrize("margin, values, verdict", [
    ("rule", [(0.5, 0.01), (0.8, 0.01)], "agrees"),
    ("rule", [(0.5, 0.01), (0.93, 0.0)], "agrees"),        # 5 % beyond 0.9
    ("rule", [(0.5, 0.01), (1.2, 0.01)], "differs"),
    ("rule", [(0.5, 0.01), (1.0, math.nan)], "inconclusive"),
    ("significant", [(1.5, 0.1)], "agrees"),
    ("significant", [(2.5, 0.1)], "differs"),
    ("significant", [(1.9, 0.1)], "inconclusive"),
])
def test_within(tmp_path, margin, values, verdict):
    lo, hi = (0.4, 0.9) if margin == "rule" else (1.0, 2.0)
    points = [{"alpha": 1.0, "phi": 0.60 + 0.01 * k, "gammadot": 1e-5,
               "values": {"v_over_w": pair}} for k, pair in enumerate(values)]
    check = {"label": "v/w", "study": [lo, hi], "test": "within", "margin": margin,
             "values": {"from": "runs", "variable": "v_over_w", "alpha": 1.0}}
    assert verdict_of(tmp_path, runs_world(points), check) == verdict


def _mu_ratio_data(ratios):
    """v/w at mu = inf (1.0) and mu = 0.1 (ratio x 1.0) at phi 0.58, 0.60."""
    points = []
    for k, (ratio, err) in enumerate(ratios):
        phi = 0.58 + 0.02 * k
        points.append({"alpha": 1.02, "phi": phi, "gammadot": 1e-7,
                       "values": {"v_over_w": (1.0, 1e-9)}})
        points.append({"alpha": 1.02, "phi": phi, "gammadot": 1e-7, "mu": 0.1,
                       "values": {"v_over_w": (ratio, err)}})
    return runs_world(points)


@pytest.mark.parametrize("ratios, verdict", [
    ([(1.0, 0.001), (1.3, 0.01)], "agrees"),         # a difference at one density
    ([(1.0, 0.001), (0.99, 0.001)], "differs"),      # the same everywhere
    ([(1.0, 0.001), (1.04, 0.01)], "inconclusive"),  # neither, within the noise
])
def test_departs_somewhere(tmp_path, ratios, verdict):
    side = {"from": "runs", "variable": "v_over_w", "alpha": 1.02, "phi_below": 0.62}
    check = {"label": "mu", "study": 1.0, "test": "departs",
             "values": {"ratio": [{**side, "mu": 0.1}, side], "pair": ["phi", "gammadot"]}}
    assert verdict_of(tmp_path, _mu_ratio_data(ratios), check, kind="trend") == \
        (f"trend-{verdict}" if verdict != "inconclusive" else verdict)


def test_a_ratio_carries_the_propagated_error(tmp_path):
    points = [{"alpha": a, "phi": 0.65, "gammadot": 1e-6, "values": {"v": (v, e)}}
              for a, v, e in ((1.02, 0.2, 0.004), (1.0, 1.0, 0.01))]
    side = {"from": "runs", "variable": "v", "phi": "phi_J", "rate": "lowest_common"}
    check = {"label": "r", "study": 0.2, "test": "equal",
             "values": {"ratio": [{**side, "alpha": 1.02}, {**side, "alpha": 1.0}],
                        "pair": ["gammadot"]}}
    row = run_row(tmp_path, runs_world(points), [check])
    assert float(row["ours"]) == pytest.approx(0.2)
    assert float(row["ours_err"]) == pytest.approx(0.2 * math.hypot(0.02, 0.01), rel=0.01)
    assert row["verdict"] == "agrees" and "alpha 1.02/1" in row["ours_at"]
    assert verdict_of(tmp_path, runs_world(points), {**check, "study": 0.3}) == "differs"


def test_lowest_common_rate_of_a_ratio(tmp_path):
    """The sides share their lowest common rate (1e-6), not each its own."""
    points = [{"alpha": 1.02, "phi": 0.65, "gammadot": g, "values": {"v": (v, 1e-4)}}
              for g, v in ((1e-7, 9.0), (1e-6, 0.2), (1e-5, 0.5))]
    points += [{"alpha": 1.0, "phi": 0.65, "gammadot": g, "values": {"v": (1.0, 1e-4)}}
               for g in (1e-6, 1e-5)]
    side = {"from": "runs", "variable": "v", "phi": "phi_J", "rate": "lowest_common"}
    check = {"label": "r", "study": 0.2, "test": "equal",
             "values": {"ratio": [{**side, "alpha": 1.02}, {**side, "alpha": 1.0}],
                        "pair": ["gammadot"]}}
    row = run_row(tmp_path, runs_world(points), [check])
    assert row["verdict"] == "agrees" and row["gammadot_range"] == "1e-06", row


def test_nearest_rate_and_lowest_density(tmp_path):
    """{nearest: 1e-5} takes the run at 1e-5; phi: lowest the lowest density."""
    points = [{"alpha": 1.0, "phi": 0.648, "gammadot": g, "values": {"frac_T": (v, 1e-3)}}
              for g, v in ((1e-6, 1.0), (1e-5, 1.57), (1e-4, 2.0))]
    points += [{"alpha": 1.02, "phi": phi, "gammadot": 1e-5, "values": {"W": (w, 1e-3)}}
               for phi, w in ((0.50, 1.0), (0.54, 1.3))]
    data = runs_world(points)
    nearest = {"from": "runs", "variable": "frac_T", "alpha": 1.0, "phi": 0.648,
               "rate": {"nearest": 1e-5}}
    row = run_row(tmp_path, data, [{"label": "T", "study": 1.57, "test": "equal",
                                    "values": nearest}])
    assert row["verdict"] == "agrees" and row["gammadot_range"] == "1e-05"
    assert verdict_of(tmp_path, data, {"label": "T", "study": 1.0, "test": "equal",
                                       "values": nearest}) == "differs"
    lowest = {"from": "runs", "variable": "W", "alpha": 1.02, "phi": "lowest"}
    row = run_row(tmp_path, data, [{"label": "W", "study": 1.0, "test": "equal",
                                    "values": lowest}])
    assert row["verdict"] == "agrees" and "phi 0.5" in row["ours_at"]
    assert verdict_of(tmp_path, data, {"label": "W", "study": 1.3, "test": "equal",
                                       "values": lowest}) == "differs"


def test_exponent(tmp_path):
    """p = gammadot^2: the local exponent is 2 (Bagnold), not 1."""
    points = [{"alpha": 1.0, "phi": 0.50, "gammadot": g, "values": {"p": (g * g, 0.01 * g * g)}}
              for g in RATES]
    values = {"exponent": {"from": "runs", "variable": "p", "alpha": 1.0, "phi_below": 0.58}}
    row = run_row(tmp_path, runs_world(points), [{"label": "q", "study": 2.0, "test": "equal",
                                                  "values": values}])
    assert row["verdict"] == "agrees" and float(row["ours"]) == pytest.approx(2.0)
    assert float(row["ours_err"]) < 0.01
    assert verdict_of(tmp_path, runs_world(points), {"label": "q", "study": 1.0,
                                                     "test": "equal", "values": values}) \
        == "differs"


# ---- trends


W0_PEAK = {1.02: 2.25, 1.05: 2.6, 1.1: 3.0, 1.2: 3.3, 1.3: 3.0, 1.4: 2.6, 1.5: 2.2,
           1.75: 1.6, 2.0: 1.3, 2.5: 1.02}
PEAK = {"label": "peak", "study": [1.1, 1.3], "at": 1.2, "test": "peak",
        "values": extrapolated()}


def test_peak(tmp_path):
    assert verdict_of(tmp_path, fitted_world("W", W0_PEAK), PEAK, kind="trend") == \
        "trend-agrees"
    # the peak stands out at 1.2, beyond every value in the window 1.4..1.75
    assert verdict_of(tmp_path, fitted_world("W", W0_PEAK),
                      {**PEAK, "study": [1.4, 1.75], "at": 1.5}, kind="trend") == \
        "trend-differs"
    for flat in ({a: 2.0 + 0.001 * math.sin(7 * a) for a in W0_PEAK},  # argmax at 2.0
                 {a: 2.0 + 0.01 * (w - 2.0) for a, w in W0_PEAK.items()}):  # at 1.2
        row = run_row(tmp_path, fitted_world("W", flat, errs=0.05), [PEAK], kind="trend")
        assert row["verdict"] == "inconclusive", row["note"]
    no_errors = fitted_world("W", W0_PEAK, errs=math.nan)
    assert verdict_of(tmp_path, no_errors, PEAK, kind="trend") == "inconclusive"
    above = {a: v for a, v in W0_PEAK.items() if a >= 1.1}  # nothing below the window
    row = run_row(tmp_path, fitted_world("W", above), [PEAK], kind="trend")
    assert row["verdict"] == "not-comparable" and "below 1.1" in row["note"]


def test_trough(tmp_path):
    """v/w(phi) at the lowest rate: its minimum at 0.652 agrees with the
    window 0.648..0.655; one at 0.62, clearly lower, differs."""
    def data(minimum):
        return runs_world([{"alpha": 1.02, "phi": phi, "gammadot": 1e-7,
                            "values": {"v_over_w": (0.1 + 20 * abs(phi - minimum), 0.002)}}
                           for phi in (0.60, 0.62, 0.64, 0.648, 0.652, 0.655, 0.66)])
    check = {"label": "min", "study": [0.648, 0.655], "at": 0.652, "test": "trough",
             "x": "phi", "values": {"from": "runs", "variable": "v_over_w", "alpha": 1.02,
                                    "rate": "lowest"}}
    assert verdict_of(tmp_path, data(0.652), check) == "agrees"
    assert verdict_of(tmp_path, data(0.62), check) == "differs"


def broken_line(alphas, at, low=0.11, first=1.0, second=0.1):
    return {a: low + first * (min(a, at) - alphas[0]) + second * max(a - at, 0.0)
            for a in alphas}


KINK = {"label": "break", "study": [1.1, 1.3], "at": 1.2, "test": "kink",
        "values": extrapolated("v_over_w")}


def test_kink(tmp_path):
    clean = broken_line(ELLIPSOIDS, 1.2)
    row = run_row(tmp_path, fitted_world("v_over_w", clean, errs=0.005), [KINK], kind="trend")
    assert row["verdict"] == "trend-agrees" and row["ours"] == "1.2", row["note"]
    late = broken_line(ELLIPSOIDS, 1.75)
    assert verdict_of(tmp_path, fitted_world("v_over_w", late, errs=0.005), KINK,
                      kind="trend") == "trend-differs"
    line = {a: 0.11 + 0.3 * (a - 1.02) for a in ELLIPSOIDS}
    assert verdict_of(tmp_path, fitted_world("v_over_w", line, errs=0.005), KINK,
                      kind="trend") == "inconclusive"


def test_A2_leaves_the_spheres_out(tmp_path):
    """A clean break at 1.2 among the ellipsoids and an 'altogether
    different' sphere value: the study file's A2 (ellipsoids) finds the break
    at 1.2; with alpha = 1.00 included the fit is pulled off it."""
    q0s = {**broken_line(ELLIPSOIDS, 1.2), 1.0: 0.6}
    data = fitted_world("v_over_w", q0s, errs=0.005, rates=(1e-7, 1e-6, 1e-5, 1e-4))
    a2 = study.load().row("A2")
    row = compare.compare_row(compare.Datasets(*data), a2)
    assert row["verdict"] == "trend-agrees" and row["ours"] == "1.2", row["note"]
    with_spheres = run_row(tmp_path, data, [{**KINK, "values": extrapolated("v_over_w",
                                                                           "all")}],
                           kind="trend")
    assert with_spheres["verdict"] != "trend-agrees" and with_spheres["ours"] != "1.2"


def test_slope(tmp_path):
    falling = {a: 0.5 / a for a in (1.2, 1.3, 1.5, 2.0, 2.5)}
    check = {"label": "s", "study": "negative", "test": "slope",
             "values": extrapolated("wz_over_gammadot", "all")}
    data = fitted_world("wz_over_gammadot", falling, errs=0.005)
    assert verdict_of(tmp_path, data, check, kind="trend") == "trend-agrees"
    assert verdict_of(tmp_path, data, {**check, "study": "positive"}, kind="trend") == \
        "trend-differs"
    flat = fitted_world("wz_over_gammadot", {a: 0.3 for a in falling}, errs=0.05)
    assert verdict_of(tmp_path, flat, check, kind="trend") == "inconclusive"


# ---- what makes a check not comparable, or an input


def test_not_comparable_when_the_lowest_rate_is_too_high(tmp_path):
    check = {"label": "W0", "study": 2.25, "test": "equal", "values": extrapolated(alpha=1.02)}
    row = run_row(tmp_path, fitted_world("W", {1.02: 2.25}), [check],
                  needs={"lowest_rate_max": 1e-8, "why": "too far from the study's 1e-8"})
    assert row["verdict"] == "not-comparable"
    assert "lowest rate 1e-07 > 1e-08 (too far from the study's 1e-8)" in row["note"]
    assert row["ours"] == "(2.25)"  # ours is still reported, marked


def test_the_rate_gate_holds_for_each_alpha(tmp_path):
    """One alpha (1.5) whose ladder starts at 1e-4 makes the peak not
    comparable, though the others reach 1e-7 (before: the lowest rate over
    all alphas qualified every alpha)."""
    data = fitted_world("W", W0_PEAK, rates_of={1.5: (1e-4, 2e-4, 5e-4, 1e-3)})
    row = run_row(tmp_path, data, [PEAK], kind="trend",
                  needs={"lowest_rate_max": 1e-6, "why": "two decades"})
    assert row["verdict"] == "not-comparable", row["note"]
    assert "lowest rate > 1e-06 at alpha 1.5 (1e-04) (1 of 10)" in row["note"]


def test_not_comparable_without_a_run_in_the_study_range(tmp_path):
    points = [{"alpha": 1.02, "phi": 0.65, "gammadot": g, "values": {"W": (1.0, 0.01)}}
              for g in (1e-3, 1e-2)]
    check = {"label": "W", "study": 1.0, "test": "equal",
             "values": {"from": "runs", "variable": "W", "alpha": 1.02, "phi": "phi_J",
                        "rate": {"nearest": 1e-5}}}
    row = run_row(tmp_path, runs_world(points), [check],
                  needs={"max_rate": 1e-4, "lowest_rate_max": 1e-4, "why": "at 1e-5"})
    assert row["verdict"] == "not-comparable"
    assert "lowest rate 1e-03 > 1e-04 (at 1e-5)" in row["note"]
    assert row["gammadot_range"] == "1e-03" and row["ours"] == "(1)"


@pytest.mark.parametrize("values, message", [
    ({"from": "runs", "variable": "W", "alpha": 1.02, "phi_below": 0.58},
     "no runs of W at alpha 1.02, phi < 0.58"),
    ({"from": "extrapolated", "variable": "W", "alpha": 3.0, "phi": "phi_J"},
     "no phi_J for alpha 3"),
    ({"from": "extrapolated", "variable": "sigma", "alpha": 1.02, "phi": "phi_J"},
     "extrapolations.nc has no sigma_0"),
])
def test_not_comparable_when_data_are_missing(tmp_path, values, message):
    row = run_row(tmp_path, fitted_world("W", {1.02: 2.0}),
                  [{"label": "x", "study": 1.0, "test": "equal", "values": values}])
    assert row["verdict"] == "not-comparable" and message in row["note"], row["note"]
    assert row["ours"] == compare.NONE


@pytest.mark.parametrize("converged, q0, err, message", [
    (False, 0.04, 0.01, "did not converge"),
    (True, -1.8, 2.5, "outside its physical range 0..inf"),
    (True, 0.3, 1.5, "as wide as its physical range"),
])
def test_a_fit_that_does_not_stand_for_its_limit(tmp_path, converged, q0, err, message):
    """Not converged, a fraction T0 = -1.8 +- 2.5 (T >= 0), or an error
    wider than the fractions' scale: not comparable, whatever the value."""
    data = fitted_world("frac_T", {1.02: q0}, errs=err, converged=converged)
    row = run_row(tmp_path, data, [{"label": "T0", "study": q0, "test": "equal",
                                    "values": extrapolated("frac_T", 1.02)}])
    assert row["verdict"] == "not-comparable" and message in row["note"], row["note"]


@pytest.mark.parametrize("err, verdict", [(800.0, "not-comparable"), (1.9, "agrees")])
def test_a_fit_error_as_large_as_every_value_fitted_says_nothing(tmp_path, err, verdict):
    """W has an open range (no width of its own): W0 = 2 +- 800 (values
    about 2, a W0 and a slope that trade off) is not determined; +- 1.9
    is a (weak) value."""
    data = fitted_world("W", {1.02: 2.0}, errs=err)
    row = run_row(tmp_path, data, [{"label": "W0", "study": 2.0, "test": "equal",
                                    "values": extrapolated("W", 1.02)}])
    assert row["verdict"] == verdict, row["note"]
    if verdict == "not-comparable":
        assert "an error as large as the values fitted" in row["note"], row["note"]


def test_a_ratio_of_one_run_by_itself_is_not_a_ratio(tmp_path):
    points = [{"alpha": 1.02, "phi": 0.65, "gammadot": 1e-4, "values": {"W": (2.0, 0.01)}}]
    side = {"from": "runs", "variable": "W", "alpha": 1.02, "phi": "phi_J"}
    values = {"ratio": [{**side, "rate": "highest"}, {**side, "rate": "lowest"}], "pair": []}
    row = run_row(tmp_path, runs_world(points), [{"label": "r", "study": 1.0,
                                                  "test": "equal", "values": values}])
    assert row["verdict"] == "not-comparable" and "same run" in row["note"]


def test_a_configured_phi_J_is_an_input_and_a_determined_one_is_compared(tmp_path):
    check = {"label": "phi_J", "study": 0.652, "printed": "0.652", "relative": 0,
             "test": "equal", "values": {"from": "phi_J", "alpha": 1.02}}
    runs, ex, _ = fitted_world("W", {1.02: 2.0})
    configured = phi_J_table({1.02: 0.652}, configured=True)
    row = run_row(tmp_path, (runs, ex, configured), [check])
    assert row["verdict"] == "input" and row["ours"] == "0.652" and "configured" in row["note"]
    for value, verdict in ((0.6521, "agrees"), (0.654, "differs")):
        determined = phi_J_table({1.02: value}, err=0.0005, lowest=1e-8, highest=1e-4)
        assert verdict_of(tmp_path, (runs, ex, determined), check) == verdict


def test_the_phi_J_rates_are_those_of_its_scan(tmp_path):
    """A5's gate reads the rates behind each phi_J (phi_J.nc), not the
    ladder at phi_J (which here reaches 1e-7)."""
    check = {"label": "max", "study": [1.4, 1.75], "at": 1.5, "test": "peak",
             "values": {"from": "phi_J", "alpha": "all", "configured": False}}
    values = {1.0: 0.648, 1.2: 0.66, 1.5: 0.70, 2.0: 0.67, 2.5: 0.65}
    runs, ex, _ = fitted_world("W", {a: 1.0 for a in values})
    needs = {"lowest_rate_max": 1e-6, "why": "small-rate power law"}
    low = phi_J_table(values, lowest=1e-8, highest=1e-4)
    assert verdict_of(tmp_path, (runs, ex, low), check, kind="trend",
                      needs=needs) == "trend-agrees"
    high = phi_J_table(values, lowest=1e-3, highest=1e-2)
    row = run_row(tmp_path, (runs, ex, high), [check], kind="trend", needs=needs)
    assert row["verdict"] == "not-comparable", row["note"]
    assert "lowest rate > 1e-06 at all 5 (alpha 1 .. alpha 2.5), at best 1e-03" in row["note"]


# ---- rows and the table


def test_row_verdicts():
    assert compare.row_verdict(["agrees", "differs", "not-comparable"]) == "differs"
    assert compare.row_verdict(["agrees", "inconclusive", "not-comparable"]) == \
        "not-comparable"
    assert compare.row_verdict(["agrees", "inconclusive"]) == "inconclusive"
    assert compare.row_verdict(["agrees", "input"]) == "agrees"
    assert compare.row_verdict(["input"]) == "input"
    assert compare.row_verdict(["agrees"], trend=True) == "trend-agrees"
    assert compare.row_verdict(["differs"], trend=True) == "trend-differs"
    assert compare.row_verdict(["inconclusive"], trend=True) == "inconclusive"


def test_one_differing_check_makes_the_row_differ_and_cells_are_labelled(tmp_path):
    data = fitted_world("W", {1.02: 2.25})
    good = {"label": "a", "study": 2.25, "printed": "≈ 2.25", "test": "equal",
            "values": extrapolated(alpha=1.02)}
    bad = {**good, "label": "b", "study": 3.0, "printed": "3.0"}
    missing = {**good, "label": "c", "values": extrapolated(alpha=3.0)}
    assert run_row(tmp_path, data, [good, missing])["verdict"] == "not-comparable"
    row = run_row(tmp_path, data, [good, bad, missing])
    assert row["verdict"] == "differs"
    assert row["note"].count(compare.NOTE_SEPARATOR) == 2
    assert row["study"] == "a: ≈ 2.25; b: 3.0; c: ≈ 2.25"
    assert row["ours"] == f"a: 2.25; b: 2.25; c: {compare.NONE}"
    assert "; ;" not in row["ours_err"] and row["ours_err"].startswith("a: 0.01")


def test_summary_counts_every_verdict():
    rows = [{"verdict": v} for v in ("agrees", "agrees", "input", "inconclusive")]
    assert compare.summary(rows) == ("2 agrees, 0 differs, 0 trend-agrees, 0 trend-differs, "
                                     "1 inconclusive, 0 not-comparable, 1 input")


# ---- the study file


def test_study_covers_exactly_the_reported_ids():
    ids = study.load().ids
    assert ids == [f"S{k}" for k in range(1, 16)] + [f"A{k}" for k in range(1, 9)]


def test_the_transcribed_values():
    """S3's and S4's fractions add up to 1, X is the negative one; the signs
    of S7 (-gRT0), S10 (-[wz/gammadot]0) and S8; the configured and
    determined phi_J of S1, S2; S11 on fig 4's window; A2 on the
    ellipsoids."""
    reference = study.load()
    for row_id in ("S3", "S4"):
        values = [c.study for c in reference.row(row_id).checks]
        assert sum(values) == pytest.approx(1.0, abs=1e-12), row_id
        assert values[1] < 0 < min(values[0], values[2])
    assert [c.study for c in reference.row("S3").checks] == [1.57, -1.13, 0.56]
    assert [c.study for c in reference.row("S4").checks] == [0.04, -0.02, 0.98]
    assert reference.value("S7", "gRT") == -0.045
    assert reference.value("S10", "wz_over_gammadot") == -0.5
    assert reference.value("S8", "gRT") == -0.996
    assert reference.value("S4", "frac_R") == 0.98
    assert [reference.row(r).checks[0].study for r in ("S1", "S2")] == [0.648, 0.652]
    assert [reference.row(r).checks[0].printed for r in ("S5", "S9")] == ["≈ 0.11", "≈ 0.6"]
    assert reference.row("S11").checks[0].values["phi_min"] == 0.60
    assert reference.row("A2").checks[0].values["alpha"] == "ellipsoids"
    assert reference.row("S14").checks[0].needs["lowest_rate_max"] == 1e-8


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["rows"].append(dict(d["rows"][0])), "row S1 appears twice"),
    (lambda d: d["rows"][2]["checks"][0].update(test="similar"), "test must be one of"),
    (lambda d: d["rows"][2]["checks"][0].update(study="1.57"), "must be a number"),
    (lambda d: d["rows"][2]["checks"][0]["values"].update(rate="slow"), "rate must be"),
    (lambda d: d["rows"][0].pop("checks"), "row S1 has no checks"),
    (lambda d: d["rows"][2]["checks"][0].update(printed="1.75"),
     "does not show the study's number 1.57"),
    (lambda d: d["rows"][14]["checks"][0].update(unit=1), "unit applies to"),
])
def test_a_malformed_study_file_is_refused(tmp_path, edit, message):
    document = yaml.safe_load(study.default_path().read_text(encoding="utf-8"))
    edit(document)
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(document, allow_unicode=True))
    with pytest.raises(study.StudyError, match=message):
        study.load(path)


# ---- the real study file on synthetic worlds with known verdicts

ALPHAS = (1.0,) + ELLIPSOIDS
PHI_J = {1.0: 0.648, 1.02: 0.652, 1.05: 0.656, 1.1: 0.662, 1.2: 0.672, 1.3: 0.68,
         1.4: 0.686, 1.5: 0.688, 1.75: 0.684, 2.0: 0.676, 2.5: 0.66}
SWEEP_PHIS = (0.50, 0.54, 0.58, 0.60, 0.62, 0.64, 0.648, 0.652, 0.655, 0.66)
STUDY_LADDER = tuple(m * 10.0 ** e for e in range(-8, -4) for m in (1, 2, 5)) + (1e-4,)
STUDY_SWEEP = (1e-8, 1e-5, 1e-4)
QUICK_LADDER = (1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2)
QUICK_SWEEP = (1e-4, 1e-3, 1e-2)
#: The gammadot -> 0 values the study reports, and the shapes it describes.
W0 = dict(zip(ELLIPSOIDS, (2.25, 2.6, 3.0, 3.3, 3.0, 2.6, 2.2, 1.6, 1.3, 1.02)))
WZ0 = dict(zip(ALPHAS, (0.5, 0.5, 0.5, 0.5, 0.5, 0.4, 0.32, 0.25, 0.15, 0.1, 0.05)))


def _piecewise(a, at, first, second):
    return first * (min(a, at) - 1.02) + second * max(a - at, 0.0)


def world_values(alpha, phi, g, mu, change=None):
    """Every quantity of a world that behaves as the study says
    (docs/comparison.md), at one run; ``change`` overrides some."""
    s = math.sqrt(g / 1e-4)  # 1 at the study's top rate, 0.01 at its lowest
    sphere, at_J = alpha == 1.0, math.isclose(phi, PHI_J[alpha])
    if sphere:
        T0, X0 = 1.57, -1.13
    else:
        T0 = 0.04 + _piecewise(alpha, 1.2, 0.5, 0.05)
        X0 = -0.02 + _piecewise(alpha, 1.2, -0.2, 0.02)
    R0 = 1.0 - T0 - X0
    dT = 0.0 if sphere else 1.53 * s
    dX = 0.0 if sphere else -1.11 * s
    if sphere:
        vw = 0.5 + 2 * max(phi - 0.60, 0.0) + 0.01 * s
    elif at_J:
        vw = 0.11 + _piecewise(alpha, 1.2, 1.0, 0.1) + 0.44 * s
    else:
        vw = 0.11 + 30 * abs(phi - 0.652) + 0.44 * s
    if mu != math.inf and phi < 0.61 and g < 1e-7 * 1.01:
        vw *= 1.3  # the capped model departs below 0.62, at the lowest rate only
    values = {
        "frac_T": T0 + dT, "frac_X": X0 + dX, "frac_R": R0 - dT - dX,
        "v_over_w": vw,
        "wz_over_gammadot": -WZ0[alpha] - 0.05 * s,
        "gRT": -0.995 if phi < 0.58 else (-0.6 if sphere else -0.045 - 0.5 * s),
        "z": 1.5 if phi < 0.56 else (3.0 if phi < 0.59 else 5.0),
        "p": g ** 2 if phi < 0.56 else (g if phi < 0.63 else
                                        (1 + math.exp(-((alpha - 1.28) / 0.15) ** 2)) * g ** 0.4),
        "v": g * 5 * (1.0 if sphere else 0.2 + 0.8 * s),
        "w": g * 10 * (1.0 if sphere else 1.2 - 0.2 * s),
        "vC_over_gammadot": 2.0 if sphere else (2.2 if at_J else 1.6),
    }
    if not sphere:
        WJ = W0[alpha] - (W0[alpha] - 1.4) * s  # at phi_J: 1.4 at 1e-4
        values["W"] = WJ if at_J else 1 + (WJ - 1) * math.exp(-((phi - 0.652) / 0.03) ** 2)
    for name, fn in (change or {}).items():
        if name in values:
            values[name] = fn(alpha, phi, g, mu, values[name])
    return values


def world(ladder, sweep, alphas=ALPHAS, configured=(), scan=(1e-8, 1e-4), n=N,
          change=None):
    """runs.nc, extrapolations.nc (fitted as the pipeline does) and phi_J.nc
    of the world: a ladder at phi_J(alpha) for every alpha, density sweeps
    at ``sweep`` for the spheres and alpha = 1.02 (also with mu = 0.1 from
    0.58), phi_J determined from scans at ``scan`` unless ``configured``."""
    scenes = {(a, PHI_J[a], g, math.inf) for a in alphas for g in ladder}
    scenes |= {(a, phi, g, math.inf) for a in (1.0, 1.02) for phi in SWEEP_PHIS
               for g in sweep}
    scenes |= {(1.02, phi, g, 0.1) for phi in SWEEP_PHIS if phi >= 0.58 for g in sweep}
    points = []
    for a, phi, g, mu in sorted(scenes):
        values = world_values(a, phi, g, mu, change)
        points.append({"alpha": a, "phi": phi, "gammadot": g, "mu": mu, "N": n,
                       "values": {k: (v, 0.005 * abs(v) + 1e-12) for k, v in values.items()}})
    runs = runs_table(points)
    names = [name for name in EXTRAPOLATED if name in runs]
    ex = fit_dataset(to_grid(runs), dim="gammadot", variables=names)
    phi_J = phi_J_table({a: PHI_J[a] for a in alphas}, configured=set(configured),
                        lowest=scan[0], highest=scan[1])
    return runs, ex, phi_J


def verdicts(data):
    return {r["id"]: r["verdict"] for r in compare.compare(study.load(),
                                                           compare.Datasets(*data))}


@pytest.fixture(scope="module")
def study_world():
    return world(STUDY_LADDER, STUDY_SWEEP)


def test_a_world_that_behaves_as_the_study_says_agrees_everywhere(study_world):
    rows = compare.compare(study.load(), compare.Datasets(*study_world))
    wrong = {r["id"]: (r["verdict"], r["note"]) for r in rows
             if r["verdict"] not in ("agrees", "trend-agrees")}
    assert not wrong, wrong
    assert compare.summary(rows).startswith("15 agrees, 0 differs, 8 trend-agrees")


# the row that a change of the world makes differ, and the change; some
# changes touch a second row too (the same runs)
ALSO = {"S5": {"S12"}, "S12": {"S5"}}
CONTRARY = {
    "S3": {"frac_T": lambda a, phi, g, mu, v: v + 0.3 if a == 1.0 else v},
    "S5": {"v_over_w": lambda a, phi, g, mu, v: v + 0.2 if a == 1.02 else v},
    "S6": {"W": lambda a, phi, g, mu, v: v + 0.5 if a == 1.02 and math.isclose(phi, 0.652)
           else v},
    "S12": {"v_over_w": lambda a, phi, g, mu, v: 0.6 - 0.4 * math.sqrt(g / 1e-4)
            if a == 1.02 and math.isclose(phi, 0.652) else v},
    "S14": {"W": lambda a, phi, g, mu, v: 1.3 if phi < 0.51 and g < 2e-8 else v},
    "S15": {"z": lambda a, phi, g, mu, v: 3.0 if phi < 0.56 else v},
    "A1": {"W": lambda a, phi, g, mu, v: v + (3.0 if a == 2.0 else 0.0)},
    "A4": {"wz_over_gammadot": lambda a, phi, g, mu, v: v - 0.5 if a == 2.5 else v},
    "A8": {"vC_over_gammadot": lambda a, phi, g, mu, v: 1.8 if a == 1.02 and phi > 0.65
           else v},
}


@pytest.mark.parametrize("row_id", sorted(CONTRARY))
def test_a_world_that_contradicts_one_statement_differs_there(row_id):
    data = world(STUDY_LADDER, STUDY_SWEEP, change=CONTRARY[row_id])
    found = verdicts(data)
    expected = "trend-differs" if row_id.startswith("A") else "differs"
    assert found[row_id] == expected, found[row_id]
    others = {k for k, v in found.items() if v.endswith("differs") and k != row_id}
    assert others == ALSO.get(row_id, set()), found


#: At the quick scale's rates (1e-4..1e-2, phi_J(1.00) and phi_J(1.02)
#: configured, the others from scans at 1e-3..1e-2): what can be tested is.
QUICK = {"S1": "input", "S2": "input", "S3": "agrees", "S8": "agrees", "S9": "agrees",
         "S10": "agrees"}


def test_at_the_quick_scale_rates_little_is_comparable_and_nothing_differs():
    data = world(QUICK_LADDER, QUICK_SWEEP, alphas=(1.0, 1.02, 1.5, 2.0),
                 configured=(1.0, 1.02), scan=(1e-3, 1e-2), n=256)
    found = verdicts(data)
    assert found == {k: QUICK.get(k, "not-comparable") for k in found}, found
    rows = compare.compare(study.load(), compare.Datasets(*data))
    s4 = next(r for r in rows if r["id"] == "S4")
    assert s4["ours"].startswith("T0: (0.04") and "lowest rate 1e-04 > 1e-06" in s4["note"]
    a5 = next(r for r in rows if r["id"] == "A5")
    assert "lowest rate > 1e-06 at all 2: alpha 1.5 (1e-03), alpha 2 (1e-03)" in a5["note"]


# ---- the command line


def _write(datasets, folder):
    paths = []
    for name, ds in zip(("runs", "extrapolations", "phi_J"), datasets):
        path = folder / f"{name}.nc"
        if name == "runs":
            write_runs(ds, path)
        else:
            ds.to_netcdf(path, engine="netcdf4")
        paths.append(str(path))
    return paths


def test_command_line_writes_csv_and_markdown(tmp_path, study_world, capsys):
    import csv

    runs, ex, phi = _write(study_world, tmp_path)
    out_csv, out_md = tmp_path / "comparison.csv", tmp_path / "comparison.md"
    status = analysis_main(["compare", "--runs", runs, "--extrapolations", ex, "--phi-j", phi,
                            "--scale", "synthetic", "--csv", str(out_csv), "--md",
                            str(out_md)])
    out = capsys.readouterr()
    assert status == 0, out.err
    assert "(15 agrees, 0 differs, 8 trend-agrees, 0 trend-differs, 0 inconclusive, " \
           "0 not-comparable, 0 input)" in out.out
    with open(out_csv, newline="") as handle:
        table = list(csv.DictReader(handle))
    assert [r["id"] for r in table] == study.load().ids
    assert list(table[0]) == list(compare.COLUMNS)
    text = out_md.read_text()
    assert "scale `synthetic`" in text and "half a unit of the study's last printed" in text
    assert "Verdicts: 15 agrees, 0 differs" in text
    assert all(f"| {i} |" in text for i in study.load().ids)
    assert "≈ 0.11" in text


@pytest.mark.parametrize("which", ["runs", "extrapolations", "phi_J", "malformed"])
def test_command_line_refuses_a_missing_or_malformed_input(tmp_path, which):
    data = fitted_world("W", {1.02: 2.0})
    runs, ex, phi = _write((data[0], data[1], data[2]), tmp_path)
    paths = {"runs": runs, "extrapolations": ex, "phi_J": phi}
    if which == "malformed":
        paths["runs"] = phi  # a phi_J file is not an aggregate of runs
    else:
        paths[which] = str(tmp_path / "missing.nc")
    result = subprocess.run(
        [sys.executable, "-m", "analysis", "compare", "--runs", paths["runs"],
         "--extrapolations", paths["extrapolations"], "--phi-j", paths["phi_J"],
         "--scale", "x", "--csv", str(tmp_path / "c.csv"), "--md", str(tmp_path / "c.md")],
        capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: compare:"), result.stderr
    assert ("missing.nc is missing" in lines[0]) if which != "malformed" \
        else f"{phi} is not a set of runs" in lines[0]
    assert not (tmp_path / "c.csv").exists()


def test_every_option_has_help():
    import argparse

    from analysis import __main__ as cli

    parsers = []
    original = argparse.ArgumentParser.parse_args

    def capture(self, *args, **kwargs):
        parsers.append(self)
        raise SystemExit(0)

    argparse.ArgumentParser.parse_args = capture
    try:
        with pytest.raises(SystemExit):
            cli.main([])
    finally:
        argparse.ArgumentParser.parse_args = original
    sub = next(a for a in parsers[0]._actions if isinstance(a, argparse._SubParsersAction))
    for name, parser in sub.choices.items():
        for action in parser._actions:
            if not isinstance(action, argparse._HelpAction):
                assert action.help, (name, action.dest)
