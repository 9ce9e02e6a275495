"""Tests of analysis/accuracy.py: the error per strain c of a synthetic run
file whose series is an AR(1) process with a known c."""
import math

import numpy as np
import pytest
import xarray as xr

from analysis import __main__ as cli
from analysis.accuracy import accuracy_table, error_per_strain, parse_target
from synthetic_series import ar1
from timeseries.stopping import Target

PHI, INTERVAL, SAMPLES = 0.9, 0.01, 160000
#: c of an AR(1) mean: err = sigma sqrt((1 + phi)/(1 - phi) / n) with the
#: strain n * INTERVAL: c = sigma sqrt((1 + phi)/(1 - phi) * INTERVAL) = 1.0.
C_EXACT = math.sqrt((1 + PHI) / (1 - PHI) / (1 - PHI * PHI) * INTERVAL)


def synthetic_run(path):
    x, _ = ar1(SAMPLES, PHI, np.random.default_rng(5))
    strain = 2.0 + INTERVAL * np.arange(1, SAMPLES + 1)
    ds = xr.Dataset({"p_series": ("strain", 3.0 + x),
                     "wbody2_series": (("strain", "body_axis"), np.ones((SAMPLES, 3))),
                     "v_over_w": ((), 0.4, {"error_reliable": 1}),
                     "v_over_w_err": ((), 0.002)},
                    coords={"strain": strain},
                    attrs={"sample_interval": INTERVAL, "production_strain": SAMPLES * INTERVAL})
    ds.to_netcdf(path, engine="netcdf4")
    return path


def test_the_error_per_strain_of_an_ar1_series(tmp_path):
    path = synthetic_run(tmp_path / "run.nc")
    table = accuracy_table([path], [Target("p", relative=0.001), Target("v_over_w", error=1e-3)])
    p = table[(table.kind == "series") & (table.observable == "p")].iloc[0]
    assert p.production_strain == pytest.approx(SAMPLES * INTERVAL)
    assert p.reliable
    # The blocking error is uncertain by 1/sqrt(2 (n_B - 1)): about 4 % here (B = 512,
    # n_B = 312), 8 % for the quarter (n_B = 78): the tolerances are about 3 of those.
    assert p.c == pytest.approx(C_EXACT, rel=0.12)
    for fraction in ("c_0.25", "c_0.5"):  # 1/sqrt(strain) holds: c of the prefixes agree
        assert p[fraction] == pytest.approx(C_EXACT, rel=0.25)
    assert p.strain_for_target == pytest.approx((p.c / (0.001 * p.value)) ** 2)
    summary = table[(table.kind == "summary") & (table.observable == "v_over_w")].iloc[0]
    assert summary.c == pytest.approx(0.002 * math.sqrt(SAMPLES * INTERVAL))
    assert summary.strain_for_target == pytest.approx((summary.c / 1e-3) ** 2)
    assert "wbody2" not in set(table.observable)  # not a scalar series


def test_a_short_series_is_flagged_and_its_c_grows_with_the_length():
    """Correlations far longer than the prefixes: c still grows with the
    length, the error is unreliable, and the whole-run c is a lower bound."""
    x, error = ar1(400, 0.995, np.random.default_rng(6))
    found = error_per_strain(x, INTERVAL)
    assert not found.reliable
    assert found.prefixes[0.25] < found.constant < error * math.sqrt(400 * INTERVAL)


def test_cli_prints_the_table_and_refuses_bad_input(tmp_path, capsys):
    path = synthetic_run(tmp_path / "run.nc")
    csv = tmp_path / "accuracy.csv"
    assert cli.main(["accuracy", str(path), "--target", "p=0.1%", "--csv", str(csv)]) == 0
    out = capsys.readouterr().out
    assert "strain_for_target" in out and csv.exists()
    assert cli.main(["accuracy", str(tmp_path / "missing.nc")]) == 2
    assert cli.main(["accuracy", str(path), "--target", "p"]) == 2
    err = capsys.readouterr().err
    assert err.count("error:") == 2 and "NAME=ERROR" in err
    with pytest.raises(ValueError, match="positive"):
        parse_target("p=-1")
