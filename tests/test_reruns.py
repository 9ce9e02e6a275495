"""Finished runs follow the code, not its text (slow tier).

One smoke run is built by Snakemake in a copy of the repository (its jobs
import the copy's packages); then the copy is edited:

* a comment and a docstring in engine/integrate.py, a help text in
  engine/cli.py: nothing to do;
* Snakemake started as ``python -m snakemake`` or as the venv's
  ``snakemake`` script: nothing to do either way;
* the contact stiffness changed in the force law: the run reruns.

The kernels a comment keeps are checked in tests/test_sources.py.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parent.parent
COPIED = ("Snakefile", "config.yaml", "workflow", "engine", "timeseries", "analysis",
          "figures", "plan")
RUN = "results/smoke/runs/alpha~1.00/phi~0.648/gammadot~1e-01/mu~inf/N~128.nc"
NOTHING = "Nothing to be done"


def _snakemake(launcher, repo, *args):
    env = dict(os.environ, PYTHONPATH=str(repo), PYTHONUNBUFFERED="1")
    return subprocess.run(launcher + [*args, "--snakefile", str(repo / "Snakefile"),
                                      "--cores", "2", "--config", "scale=smoke"],
                          cwd=repo, env=env, capture_output=True, text=True, timeout=1200)


MODULE = [sys.executable, "-m", "snakemake"]


@pytest.fixture(scope="module")
def repo(tmp_path_factory):
    copy = tmp_path_factory.mktemp("repo")
    for name in COPIED:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, copy / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy2(source, copy / name)
    built = _snakemake(MODULE, copy, RUN)
    assert built.returncode == 0, built.stdout[-3000:] + built.stderr[-3000:]
    assert (copy / RUN).is_file()
    return copy


class _Edited:
    """Edits of files of the copy, undone afterwards."""

    def __init__(self, repo):
        self.repo, self.saved = repo, {}

    def __call__(self, relative, old, new):
        path = self.repo / relative
        text = self.saved.setdefault(path, path.read_text())
        current = path.read_text()
        assert old in current, f"{old!r} not in {relative}"
        path.write_text(current.replace(old, new, 1))

    def undo(self):
        for path, text in self.saved.items():
            path.write_text(text)


@pytest.fixture
def edit(repo):
    edited = _Edited(repo)
    yield edited
    edited.undo()


def test_a_comment_a_docstring_or_a_help_text_reruns_nothing(repo, edit):
    edit("engine/integrate.py", "\nimport numpy as np\n",
         "\nimport numpy as np\n\n# A comment, as in a typo fix.\n")
    edit("engine/integrate.py", '"""', '"""An edited docstring.\n')
    edit("engine/cli.py", "\nimport argparse\n", "\nimport argparse  # a help text edit\n")
    out = _snakemake(MODULE, repo, RUN, "-n")
    assert out.returncode == 0, out.stderr[-2000:]
    assert NOTHING in out.stdout + out.stderr, out.stdout[-2000:]


def test_how_snakemake_is_started_reruns_nothing(repo):
    script = Path(sys.executable).with_name("snakemake")
    if not script.exists():
        pytest.skip(f"no snakemake script beside {sys.executable}")
    for launcher in ([str(script)], MODULE):
        out = _snakemake(launcher, repo, RUN, "-n")
        assert out.returncode == 0, out.stderr[-2000:]
        assert NOTHING in out.stdout + out.stderr, (launcher, out.stdout[-2000:])


def test_a_changed_force_constant_reruns_the_run(repo, edit):
    edit("engine/forces.py", "elastic = -params.k_e * (1.0 - delta)",
         "elastic = -params.k_e * (1.0 + 1e-6) * (1.0 - delta)")
    out = _snakemake(MODULE, repo, RUN, "-n")
    assert out.returncode == 0, out.stderr[-2000:]
    assert NOTHING not in out.stdout + out.stderr
    assert RUN in out.stdout and "params" in out.stdout, out.stdout[-2000:]
