"""The comparison with the study (analysis/compare.py, analysis/study.py):
the verdict logic on synthetic datasets with known answers, the study file's
coverage and validation, and the command line."""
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

ALPHAS = (1.0, 1.02, 1.1, 1.2, 1.3, 1.5, 2.0, 2.5)
RATES = (1e-7, 1e-6, 1e-5, 1e-4)
PHIS = (0.62, 0.648, 0.652, 0.66)
N = 1024
B = 0.5


def phi_J(alpha):
    return {1.0: 0.648}.get(alpha, 0.652)


def q0(name, alpha):
    """Known gammadot -> 0 values: W0 peaks at alpha = 1.2."""
    return {"W": 1.0 + 1.25 * math.exp(-((alpha - 1.2) / 0.15) ** 2),
            "v_over_w": 0.2 + 0.3 * (alpha - 1.0), "p": 1e-3, "frac_T": 0.1,
            "frac_X": -0.05, "frac_R": 0.95, "wz_over_gammadot": -0.5 / alpha,
            "gRT": -0.05}[name]


def synthetic(rates=RATES):
    """runs.nc, extrapolations.nc (fitted as the pipeline does) and phi_J.nc
    with Q = Q0 + gammadot^0.5, errors 0.5 % (+1e-6)."""
    scenes = [(a, phi, g) for a in ALPHAS for phi in sorted({phi_J(a), *PHIS})
              for g in rates]
    variables = {}
    for name in EXTRAPOLATED:
        values = np.array([q0(name, a) + g ** B for a, _, g in scenes])
        variables[name] = ("run", values)
        variables[f"{name}_err"] = ("run", 0.005 * np.abs(values) + 1e-6)
    coords = {"alpha": ("run", [s[0] for s in scenes]), "phi": ("run", [s[1] for s in scenes]),
              "gammadot": ("run", [s[2] for s in scenes]),
              "mu": ("run", [math.inf] * len(scenes)),
              "N": ("run", np.full(len(scenes), N, dtype=np.int64))}
    runs = xr.Dataset(variables, coords=coords)
    runs["source_file"] = ("run", np.array([f"run{k}.nc" for k in range(len(scenes))],
                                           dtype=object))
    ex = fit_dataset(to_grid(runs), dim="gammadot", variables=list(EXTRAPOLATED))
    phi = xr.Dataset({
        "phi_J": ("alpha", [phi_J(a) for a in ALPHAS]),
        "phi_J_err": ("alpha", [math.nan if a in (1.0, 1.02) else 0.002 for a in ALPHAS]),
        "phi_J_used": ("alpha", [phi_J(a) for a in ALPHAS]),
        "configured": ("alpha", [a in (1.0, 1.02) for a in ALPHAS]),
    }, coords={"alpha": list(ALPHAS)})
    return runs, ex, phi


@pytest.fixture(scope="module")
def datasets():
    return synthetic()


def one_row(tmp_path, checks, kind="number", needs=None, name="custom"):
    """A study of one row (id X1) with ``checks``, written and loaded."""
    row = {"id": "X1", "kind": kind, "quantity": "q", "where": "w",
           "measured": {"alpha": 1.02, "phi": "phi_J", "gammadot": "extrapolated"},
           "stated": "s", "stated_in": "t", "checks": checks}
    if needs:
        row["needs"] = needs
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"study": {"N": 1024, "rates": [1e-8, 1e-4]},
                                    "rows": [row]}))
    return study.load(path)


def run_row(tmp_path, datasets, checks, **kw):
    return compare.compare(one_row(tmp_path, checks, **kw), compare.Datasets(*datasets))[0]


EXTRAPOLATED_VW = {"from": "extrapolated", "variable": "v_over_w", "alpha": 1.02,
                   "phi": "phi_J"}


# ---- the agreement rule


@pytest.mark.parametrize("study_value, err", [(1.0, 0.1), (-2.0, 0.03), (0.5, 0.0)])
def test_rule_at_its_edges(study_value, err):
    """|ours - study| <= 2 err + 5 % |study|: just inside agrees, just outside
    does not, on both sides; no error counts as 0."""
    tol = 2 * err + 0.05 * abs(study_value)
    for side in (1, -1):
        assert compare.agrees(study_value + side * tol * (1 - 1e-9), err, study_value)
        assert not compare.agrees(study_value + side * tol * (1 + 1e-9), err, study_value)
    assert compare.tolerance(study_value, math.nan) == 0.05 * abs(study_value)


def test_rule_at_its_edges_through_a_row(tmp_path, datasets):
    """The rule applied to a run's value and error (v/w at alpha 1.02,
    phi 0.652, gammadot 1e-4): a study value at 0.999 of the tolerance
    agrees, at 1.001 differs."""
    runs = datasets[0]
    k = int(np.flatnonzero(np.isclose(runs["alpha"], 1.02) & np.isclose(runs["phi"], 0.652)
                           & np.isclose(runs["gammadot"], 1e-4))[0])
    v, e = float(runs["v_over_w"][k]), float(runs["v_over_w_err"][k])
    spec = {"from": "runs", "variable": "v_over_w", "alpha": 1.02, "phi": "phi_J",
            "rate": "highest"}
    for factor, verdict in ((0.999, "agrees"), (1.001, "differs")):
        # study s below v with v - s = factor (2 e + 0.05 s)
        s = (v - factor * 2 * e) / (1 + factor * 0.05)
        row = run_row(tmp_path, datasets, [{"label": "v/w", "study": s, "test": "equal",
                                            "values": spec}])
        assert row["verdict"] == verdict, row
        assert float(row["ours"]) == pytest.approx(v, rel=1e-3)
        assert row["gammadot_range"] == "1e-04" and row["N"] == "1024"


# ---- verdicts with known answers


def test_an_agreeing_and_a_differing_number(tmp_path, datasets):
    truth = q0("v_over_w", 1.02)
    row = run_row(tmp_path, datasets, [{"label": "v/w0", "study": truth, "test": "equal",
                                        "values": EXTRAPOLATED_VW}])
    assert row["verdict"] == "agrees"
    assert float(row["ours"]) == pytest.approx(truth, abs=3 * float(row["ours_err"]))
    assert row["gammadot_range"] == "1e-07..1e-04"
    row = run_row(tmp_path, datasets, [{"label": "v/w0", "study": 1.5 * truth,
                                        "test": "equal", "values": EXTRAPOLATED_VW}])
    assert row["verdict"] == "differs" and ">" in row["note"]


def test_a_trend_that_agrees_and_one_that_differs(tmp_path, datasets):
    """W0(alpha) peaks at 1.2 in the data: a window around 1.2 agrees, one
    around 1.5 differs."""
    values = {"from": "extrapolated", "variable": "W", "alpha": "ellipsoids", "phi": "phi_J"}
    row = run_row(tmp_path, datasets, [{"label": "peak", "study": [1.1, 1.3], "at": 1.2,
                                        "test": "peak", "values": values}], kind="trend")
    assert row["verdict"] == "trend-agrees", row["note"]
    assert row["ours"] == "1.2" and "peak at alpha = 1.2" in row["note"]
    row = run_row(tmp_path, datasets, [{"label": "peak", "study": [1.4, 1.75], "at": 1.5,
                                        "test": "peak", "values": values}], kind="trend")
    assert row["verdict"] == "trend-differs", row["note"]


def test_slope_and_break(tmp_path, datasets):
    """[v/w]0 rises linearly with alpha (no break); -[wz/gammadot]0 = 1/(2
    alpha) falls."""
    vw = {"from": "extrapolated", "variable": "v_over_w", "alpha": "all", "phi": "phi_J"}
    wz = {"from": "extrapolated", "variable": "wz_over_gammadot", "sign": -1,
          "alpha": "all", "phi": "phi_J"}
    rows = [run_row(tmp_path, datasets, [check], kind="trend") for check in (
        {"label": "up", "study": "positive", "test": "slope", "values": vw},
        {"label": "down", "study": "positive", "test": "slope", "values": wz},
        {"label": "down", "study": "negative", "test": "slope", "values": wz},
        {"label": "break", "study": [1.1, 1.3], "at": 1.2, "test": "kink", "values": vw})]
    assert [r["verdict"] for r in rows] == ["trend-agrees", "trend-differs", "trend-agrees",
                                            "trend-differs"], [r["note"] for r in rows]
    assert float(rows[0]["ours"]) == pytest.approx(0.3, rel=0.05)


def test_not_comparable_when_the_lowest_rate_is_too_high(tmp_path, datasets):
    row = run_row(tmp_path, datasets, [{"label": "v/w0", "study": q0("v_over_w", 1.02),
                                        "test": "equal", "values": EXTRAPOLATED_VW}],
                  needs={"lowest_rate_max": 1e-8, "why": "too far from the study's 1e-8"})
    assert row["verdict"] == "not-comparable"
    assert "lowest rate 1e-07 > 1e-08 (too far from the study's 1e-8)" in row["note"]
    assert row["ours"] != ""  # ours is still reported


def test_not_comparable_without_a_run_in_the_study_range(tmp_path):
    """Runs only above max_rate: not comparable, and ours comes from the
    runs there are."""
    data = synthetic(rates=(1e-3, 2e-3, 5e-3, 1e-2))
    spec = {"from": "runs", "variable": "W", "alpha": 1.02, "phi": "phi_J",
            "rate": {"nearest": 1e-5}}
    row = run_row(tmp_path, data, [{"label": "W", "study": 1.0, "test": "equal",
                                    "values": spec}],
                  needs={"max_rate": 1e-4, "lowest_rate_max": 1e-4, "why": "at 1e-5"})
    assert row["verdict"] == "not-comparable"
    assert "lowest rate 1e-03 > 1e-04 (at 1e-5)" in row["note"]
    assert row["gammadot_range"] == "1e-03" and row["ours"]


@pytest.mark.parametrize("values, message", [
    ({"from": "runs", "variable": "W", "alpha": 1.02, "phi_below": 0.58},
     "no runs of W at alpha 1.02, phi < 0.58"),
    ({"from": "extrapolated", "variable": "W", "alpha": 3.0, "phi": "phi_J"},
     "no phi_J for alpha 3"),
    ({"from": "extrapolated", "variable": "sigma", "alpha": 1.02, "phi": "phi_J"},
     "extrapolations.nc has no sigma_0"),
])
def test_not_comparable_when_data_are_missing(tmp_path, datasets, values, message):
    row = run_row(tmp_path, datasets, [{"label": "x", "study": 1.0, "test": "equal",
                                        "values": values}])
    assert row["verdict"] == "not-comparable" and message in row["note"], row["note"]


def test_not_comparable_when_a_fit_did_not_converge(tmp_path, datasets):
    runs, ex, phi = datasets
    ex = ex.copy()
    ex["v_over_w_converged"] = xr.zeros_like(ex["v_over_w_converged"])
    row = compare.compare(one_row(tmp_path, [{"label": "v/w0", "study": 0.206,
                                              "test": "equal",
                                              "values": EXTRAPOLATED_VW}]),
                          compare.Datasets(runs, ex, phi))[0]
    assert row["verdict"] == "not-comparable"
    assert "fit of v_over_w at alpha 1.02, phi 0.652 did not converge" in row["note"]


def test_a_ratio_of_one_run_by_itself_is_not_a_ratio(tmp_path):
    """With a single rate, highest / lowest is the same run: not comparable
    (not a ratio of 1)."""
    data = synthetic(rates=(1e-4,))
    side = {"from": "runs", "variable": "W", "alpha": 1.02, "phi": "phi_J"}
    values = {"ratio": [{**side, "rate": "highest"}, {**side, "rate": "lowest"}], "pair": []}
    row = run_row(tmp_path, data, [{"label": "r", "study": 1.0, "test": "equal",
                                    "values": values}])
    assert row["verdict"] == "not-comparable" and "same run" in row["note"]


def test_one_differing_check_makes_the_row_differ(tmp_path, datasets):
    good = {"label": "a", "study": q0("v_over_w", 1.02), "test": "equal",
            "values": EXTRAPOLATED_VW}
    bad = {**good, "label": "b", "study": 2.0}
    missing = {**good, "label": "c", "values": {**EXTRAPOLATED_VW, "alpha": 3.0}}
    assert run_row(tmp_path, datasets, [good, missing])["verdict"] == "not-comparable"
    row = run_row(tmp_path, datasets, [good, bad, missing])
    assert row["verdict"] == "differs"
    assert row["note"].count(compare.NOTE_SEPARATOR) == 2


# ---- the study file


def test_study_covers_exactly_the_reported_ids():
    ids = study.load().ids
    assert ids == [f"S{k}" for k in range(1, 16)] + [f"A{k}" for k in range(1, 9)]


def test_every_id_of_the_study_is_a_row_of_the_table(datasets):
    reference = study.load()
    rows = compare.compare(reference, compare.Datasets(*datasets))
    assert [r["id"] for r in rows] == reference.ids
    assert all(set(r) == set(compare.COLUMNS) for r in rows)
    assert all(r["verdict"] in compare.VERDICTS for r in rows)
    kinds = {row.id: row.kind for row in reference.rows}
    for r in rows:  # trend rows carry trend verdicts
        assert r["verdict"].startswith("trend-") == (kinds[r["id"]] == "trend" and
                                                     r["verdict"] != "not-comparable")


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["rows"].append(dict(d["rows"][0])), "row S1 appears twice"),
    (lambda d: d["rows"][2]["checks"][0].update(test="similar"), "test must be one of"),
    (lambda d: d["rows"][2]["checks"][0].update(study="1.57"), "must be a number"),
    (lambda d: d["rows"][2]["checks"][0]["values"].update(rate="slow"), "rate must be"),
    (lambda d: d["rows"][0].pop("checks"), "row S1 has no checks"),
])
def test_a_malformed_study_file_is_refused(tmp_path, edit, message):
    document = yaml.safe_load(study.default_path().read_text(encoding="utf-8"))
    edit(document)
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(document, allow_unicode=True))
    with pytest.raises(study.StudyError, match=message):
        study.load(path)


def test_study_values_in_the_variables_sign():
    reference = study.load()
    assert reference.value("S7", "gRT") == -reference.row("S7").checks[0].study
    assert reference.value("S4", "frac_R") == reference.row("S4").checks[2].study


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


def test_command_line_writes_csv_and_markdown(tmp_path, datasets, capsys):
    import csv

    runs, ex, phi = _write(datasets, tmp_path)
    out_csv, out_md = tmp_path / "comparison.csv", tmp_path / "comparison.md"
    status = analysis_main(["compare", "--runs", runs, "--extrapolations", ex, "--phi-j", phi,
                            "--scale", "synthetic", "--csv", str(out_csv), "--md",
                            str(out_md)])
    assert status == 0, capsys.readouterr().err
    with open(out_csv, newline="") as handle:
        table = list(csv.DictReader(handle))
    assert [r["id"] for r in table] == study.load().ids
    assert list(table[0]) == list(compare.COLUMNS)
    text = out_md.read_text()
    assert "scale `synthetic`" in text and "2 ours_err + 5 %" in text
    assert all(f"| {i} |" in text for i in study.load().ids)


@pytest.mark.parametrize("which", ["runs", "extrapolations", "phi_J", "malformed"])
def test_command_line_refuses_a_missing_or_malformed_input(tmp_path, datasets, which):
    runs, ex, phi = _write(datasets, tmp_path)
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
