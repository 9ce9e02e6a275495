"""Tests of timeseries/errors.py: blocking and jackknife errors of
correlated series with known answers."""
import subprocess
import sys

import numpy as np
import pytest

from synthetic_series import ar1
from timeseries import errors as st


def test_independent_samples_give_the_naive_error():
    rng = np.random.default_rng(1)
    x = rng.normal(size=4096)
    mean, error, block, reliable = st.mean_error(x)
    assert mean == pytest.approx(x.mean())
    assert error == pytest.approx(1 / np.sqrt(4096), rel=0.25)
    assert reliable


@pytest.mark.parametrize("phi", [0.5, 0.9])
def test_correlated_series_error_matches_the_known_value(phi):
    rng = np.random.default_rng(2)
    errors = []
    for _ in range(20):
        x, exact = ar1(8192, phi, rng)
        _, error, block, reliable = st.mean_error(x)
        assert reliable
        errors.append(error / exact)
    # the estimate is unbiased within its own scatter
    assert np.mean(errors) == pytest.approx(1.0, abs=0.1)
    # and much larger than the naive error for strong correlation
    naive = np.std(x) / np.sqrt(x.size)
    assert error > (2.0 if phi == 0.9 else 1.3) * naive


def test_jackknife_of_the_mean_is_batch_means():
    rng = np.random.default_rng(3)
    x = rng.normal(size=1000) + 5.0
    value, error = st.jackknife(lambda m: m, [x], 50)
    blocks = x.reshape(20, 50).mean(axis=1)
    assert value == pytest.approx(x.mean())
    assert error == pytest.approx(np.std(blocks, ddof=1) / np.sqrt(20), rel=1e-10)


def test_jackknife_of_a_ratio_propagates_errors_and_correlations():
    rng = np.random.default_rng(4)
    n = 20000
    a = 2.0 + 0.1 * rng.normal(size=n)
    b = 4.0 + 0.1 * rng.normal(size=n)
    value, error = st.jackknife(lambda p, q: p / q, [a, b], 100)
    expected = 0.5 * np.sqrt((0.1 / 2.0) ** 2 + (0.1 / 4.0) ** 2) / np.sqrt(n)
    assert value == pytest.approx(a.mean() / b.mean())
    assert error == pytest.approx(expected, rel=0.2)
    # a difference of fully correlated series has no error
    value, error = st.jackknife(lambda p, q: p - q, [a, a + 1.0], 100)
    assert value == pytest.approx(-1.0) and error == pytest.approx(0.0, abs=1e-12)


def test_short_or_constant_series():
    assert np.isnan(st.mean_error(np.array([1.0]))[1])
    assert st.mean_error(np.full(100, 3.0))[:2] == (3.0, 0.0)
    assert st.optimal_block_size(np.arange(4.0))[1] is False
    value, error = st.jackknife(lambda m: m, [np.zeros(0)], 1)
    assert np.isnan(value) and np.isnan(error)


def test_blocking_levels_shapes():
    sizes, errors, error_errors = st.blocking_levels(np.arange(100.0))
    assert list(sizes) == [1, 2, 4, 8, 16, 32]
    assert errors.shape == error_errors.shape == sizes.shape
    with pytest.raises(ValueError):
        st.blocking_levels(np.zeros((3, 3)))


def test_timeseries_imports_neither_numba_nor_engine_nor_analysis():
    """The engine and the analysis both use the package, so it depends on
    neither of them (and the analysis side must stay free of numba)."""
    code = ("import sys, pkgutil, importlib, timeseries; "
            "[importlib.import_module('timeseries.' + m.name) "
            " for m in pkgutil.iter_modules(timeseries.__path__)]; "
            "bad = [m for m in sys.modules "
            "       if m.split('.')[0] in ('numba', 'engine', 'analysis')]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_engine_source_hash_follows_the_timeseries_package(tmp_path, monkeypatch):
    """A run's summary (and its stopping rules) come from timeseries/, so an
    edit there changes the code version of runs and checkpoints (and reruns
    the workflow's runs, whose param is this hash)."""
    from engine import checkpoint
    for relative in ("engine/run/driver.py", "timeseries/errors.py", "analysis/fits.py"):
        (tmp_path / relative).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / relative).write_text("x = 1\n")
    monkeypatch.setattr(checkpoint, "_PACKAGE_ROOT", tmp_path)
    source_hash = checkpoint.source_hash.__wrapped__  # bypass the cache
    before = source_hash()
    (tmp_path / "analysis/fits.py").write_text("x = 2\n")
    assert source_hash() == before
    (tmp_path / "timeseries/errors.py").write_text("x = 2\n")
    assert source_hash() != before
    # and so does an edit of the run driver, a subpackage of the engine
    before = source_hash()
    (tmp_path / "engine/run/driver.py").write_text("x = 2\n")
    assert source_hash() != before
