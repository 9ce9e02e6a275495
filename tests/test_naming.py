"""Run names read back exactly (plan/naming.py): a configured value is the
value its path hands to the engine."""
import math
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from plan import naming

FORMATS = [
    (naming.alpha_text, naming.ALPHA_PATTERN, st.floats(1.0, 10.0)),
    (naming.phi_text, naming.PHI_PATTERN, st.floats(1e-3, 0.999)),
    (naming.rate_text, naming.RATE_PATTERN, st.floats(1e-12, 1.0)),
    (naming.mu_text, naming.MU_PATTERN, st.floats(1e-3, 100.0)),
    (naming.general, naming.NUMBER_PATTERN, st.floats(1e-6, 1e3)),
]


@pytest.mark.parametrize("text, pattern, values", FORMATS,
                         ids=["alpha", "phi", "gammadot", "mu", "number"])
@given(data=st.data())
def test_every_value_reads_back_exactly_and_matches_its_wildcard(text, pattern, values, data):
    value = data.draw(values)
    name = text(value)
    assert float(name) == value
    assert re.fullmatch(pattern, name), (value, name)


@pytest.mark.parametrize("text, value, name", [
    (naming.alpha_text, 1.0, "1.00"), (naming.alpha_text, 1.02, "1.02"),
    (naming.alpha_text, 2.5, "2.50"), (naming.phi_text, 0.652, "0.652"),
    (naming.phi_text, 0.7, "0.700"), (naming.rate_text, 1e-4, "1e-04"),
    (naming.rate_text, 2e-5, "2e-05"), (naming.rate_text, 1e-8, "1e-08"),
    (naming.mu_text, math.inf, "inf"), (naming.mu_text, 0.1, "0.1"),
    (naming.general, 0.05, "0.05"), (naming.general, 1.0, "1"),
])
def test_the_names_of_earlier_runs_are_kept(text, value, name):
    """Finished runs keep their paths: the short forms are unchanged."""
    assert text(value) == name


@pytest.mark.parametrize("text, value, name", [
    (naming.alpha_text, 1.025, "1.025"), (naming.phi_text, 0.6525, "0.6525"),
    (naming.rate_text, 2.5e-4, "2.5e-04"), (naming.rate_text, 1.2345e-7, "1.2345e-07"),
    (naming.mu_text, 0.125, "0.125"), (naming.general, 0.025, "0.025"),
])
def test_a_value_that_needs_more_digits_gets_them(text, value, name):
    """The rounding of old (``.0e``: 2.5e-4 ran as 3e-4; ``.2f``: 1.025 as
    1.02) is gone."""
    assert text(value) == name


@pytest.mark.parametrize("bad", ["1.020", "1.0", "0.6520", "3.0e-04", "1.50e-04", "01e-04"])
def test_a_path_names_each_number_one_way_only(bad):
    """Trailing zeros beyond the short form are not a name (so a requested
    path that is not canonical matches no rule instead of running twice)."""
    patterns = [naming.ALPHA_PATTERN, naming.PHI_PATTERN, naming.RATE_PATTERN]
    assert not any(re.fullmatch(pattern, bad) for pattern in patterns)


@pytest.mark.parametrize("text, value", [
    (naming.rate_text, 0.0), (naming.rate_text, -1e-4), (naming.alpha_text, math.nan),
    (naming.phi_text, 1e-6), (naming.general, math.inf)])
def test_a_value_without_a_name_is_refused_in_one_line(text, value):
    with pytest.raises(naming.NamingError) as error:
        text(value)
    assert "\n" not in str(error.value) and str(value) in str(error.value)


@pytest.mark.slow
def test_a_configured_rate_and_alpha_are_run_as_configured(tmp_path):
    """With 2.5e-4 among the quick scale's rates, 1.025 among its aspect
    ratios and phi_J(1.02) configured as 0.6525, the dry run's paths and
    engine arguments carry exactly those values (they ran as 3e-4, 1.02 and
    0.652 before)."""
    import subprocess
    import sys
    from pathlib import Path

    import yaml

    repo = Path(__file__).resolve().parent.parent
    config = yaml.safe_load((repo / "config.yaml").read_text())
    quick = config["scales"]["quick"]
    quick["gammadots"] = sorted(quick["gammadots"] + [2.5e-4])
    quick["alphas"] = quick["alphas"] + [1.025]
    quick["phi_J"]["1.02"] = 0.6525
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(config))
    out = subprocess.run([sys.executable, "-m", "snakemake", "--snakefile",
                          str(repo / "Snakefile"), "--configfile", str(path), "-n", "-p",
                          "--cores", "1", "--config", "scale=quick"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    commands = [line for line in out.stdout.splitlines() if "-m engine run" in line]
    assert any("--gammadot 2.5e-04" in line and "gammadot~2.5e-04/" in line
               for line in commands)
    assert any("--alpha 1.025" in line and "alpha~1.025/" in line for line in commands)
    assert any("--alpha 1.02 --phi 0.6525" in line and "alpha~1.02/phi~0.6525/" in line
               for line in commands)
    assert not any("gammadot~3e-04" in line or "--gammadot 3e-04" in line for line in commands)
