"""The editable install follows the repository."""
import json
import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _editable():
    # Every record of the distribution: from the repository root the
    # build's shearjam.egg-info is found first, and it has no direct_url.
    urls = [dist.read_text("direct_url.json")
            for dist in metadata.distributions(name="shearjam")]
    return any(url and json.loads(url).get("dir_info", {}).get("editable") for url in urls)


@pytest.mark.skipif(not _editable(), reason="shearjam is not installed in editable mode")
def test_a_package_added_to_the_repository_is_importable_without_reinstalling(tmp_path):
    """(timeseries/ gave ModuleNotFoundError until `pip install -e .` ran
    again): the editable install puts the repository root itself on
    sys.path, so every package in it, also one added later, is importable.
    Checked in a fresh interpreter outside the repository, without
    PYTHONPATH (no package is written into the repository: another test
    process may be reading it)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([sys.executable, "-c", "import json, sys; print(json.dumps(sys.path))"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, check=True)
    entries = [Path(entry).resolve() for entry in json.loads(done.stdout) if entry]
    assert REPO in entries, entries
