"""The one digest of what a run's numbers depend on (engine/sources.py), and
the compilation cache stamped with it (engine/cache.py)."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from engine import cache, checkpoint, integrate, sources

REPO = Path(__file__).resolve().parent.parent
HASHES = Path(__file__).with_name("trajectory_hashes.py")


@pytest.fixture
def tree(tmp_path):
    """A copy of the packages behind a run's numbers (and analysis/, which is
    not among them)."""
    for package in ("engine", "timeseries", "analysis"):
        shutil.copytree(REPO / package, tmp_path / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def _edit(path, old, new):
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))


def test_the_digest_is_the_code_version_of_runs_and_the_cache_stamp():
    assert checkpoint.source_hash() == sources.results_digest()
    assert cache.sources_digest() == sources.results_digest()


def test_the_digest_covers_the_engine_and_timeseries_but_not_the_front_ends():
    modules = sources.result_modules()
    assert "engine/integrate.py" in modules and "timeseries/errors.py" in modules
    assert not set(sources.FRONT_ENDS) & set(modules)
    assert not any(m.startswith(("analysis/", "figures/")) for m in modules)


@pytest.mark.parametrize("relative, old, new", [
    ("engine/integrate.py", "\nimport numpy as np\n", "\nimport numpy as np\n# a comment\n\n"),
    ("engine/forces.py", '"""', '"""A docstring edited.\n', ),
    ("engine/cli.py", "\nimport argparse", "\nimport argparse  # help text edit\nHELP = 'x'"),
    ("engine/bench.py", "\nimport", "\nBENCH_ONLY = 1\nimport"),
    ("analysis/fits.py", "\nimport", "\nFITS_ONLY = 1\nimport"),
])
def test_edits_that_change_no_result_keep_the_digest(tree, relative, old, new):
    before = sources.results_digest(tree)
    _edit(tree / relative, old, new)
    assert sources.results_digest(tree) == before


@pytest.mark.parametrize("relative, old, new", [
    ("engine/integrate.py", "\nimport numpy as np\n", "\nimport numpy as np\nEXTRA = 1.0\n"),
    ("timeseries/errors.py", "\nimport", "\nBLOCKS = 2\nimport"),
    ("engine/run/driver.py", "\nimport", "\nDRIVER = 2\nimport"),   # a subpackage
])
def test_edits_of_the_code_change_the_digest(tree, relative, old, new):
    before = sources.results_digest(tree)
    _edit(tree / relative, old, new)
    assert sources.results_digest(tree) != before


def test_a_new_module_of_the_engine_counts(tree):
    before = sources.results_digest(tree)
    (tree / "engine" / "extra.py").write_text("X = 1\n")
    assert sources.results_digest(tree) != before


def test_a_function_whose_body_is_its_docstring_still_normalises():
    assert sources.normalised_source('def f():\n    """Only a docstring."""\n') == \
        "def f():\n    pass"


def test_engine_kernels_are_cached_under_the_digest_without_line_numbers():
    """A comment above a kernel moves its first line: numba's own cache file
    names carry that line number and its stamp is the file's bytes, so the
    engine's locator stamps with the digest and names without the line."""
    locator = integrate.advance._cache._impl.locator
    assert isinstance(locator, cache.LOCATORS)
    assert locator.get_source_stamp() == sources.results_digest()
    base = integrate.advance._cache._impl.filename_base
    assert base.startswith("integrate.advance-code.py")


def _hashes(tree, cache_dir, *names):
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(cache_dir),
               NUMBA_NUM_THREADS="1")
    done = subprocess.run([sys.executable, str(HASHES), *names], env=env, cwd=tree,
                          capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_comment_keeps_every_compiled_kernel_and_a_code_change_recompiles(tree, tmp_path):
    """Fresh processes on a copy of the engine: after a comment and a
    docstring edit in engine/integrate.py every kernel is loaded from the
    cache and the trajectory is the same; after a change of code the kernels
    are compiled anew."""
    cache_dir = tmp_path / "numba-cache"
    first = _hashes(tree, cache_dir, "spheres")
    assert first["advance"] == {"compiled": 1, "loaded": 0}
    _edit(tree / "engine/integrate.py", "\nimport numpy as np\n",
          "\nimport numpy as np\n\n# A comment that moves every kernel below it.\n")
    _edit(tree / "engine/integrate.py", '"""', '"""An edited docstring.\n')
    again = _hashes(tree, cache_dir, "spheres")
    assert again["advance"] == {"compiled": 0, "loaded": 1}
    assert again["spheres"] == first["spheres"]
    _edit(tree / "engine/contact.py", "\nimport numpy as np\n", "\nimport numpy as np\nEXTRA = 1\n")
    changed = _hashes(tree, cache_dir, "spheres")
    assert changed["advance"] == {"compiled": 1, "loaded": 0}
