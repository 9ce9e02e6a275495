"""The one digest of what a run's numbers depend on.

A run's results come from the engine's modules (the kernels, the physics, the
run driver, the measurements) and from ``timeseries/`` (the statistics of its
summary and its stopping rules). Their *code*, not their text, decides the
numbers: the digest is the SHA-256 of each such module's normalised source,

    normalised = ast.unparse(ast.parse(source) without docstrings)

so comments, docstrings, blank lines and layout drop out, while any change
of a statement, a name or a constant changes it. Left out are the front
ends, which only translate a command into a ``Scene`` and a ``RunSpec`` (both
recorded in every run file) or time a run: ``engine/cli.py``,
``engine/bench.py``, ``engine/breakdown.py`` (whose kernels are therefore
never cached: an edit of it must not leave stale ones) and
``engine/__main__.py``.

The digest is used in three places, always this function's value:

* the run files' and checkpoints' ``source_hash`` (a checkpoint of other code
  is refused; ``engine.checkpoint``);
* the workflow's param of every simulation job (Snakemake reruns a run when
  it changes; ``workflow/rules/sources.smk`` loads this file on its own, so it
  imports nothing but the standard library);
* the stamp of numba's on-disk cache (``engine.cache``): a kernel compiled
  from other code is never loaded, and a comment keeps every kernel.

The AST's text can differ between Python versions; a new Python then counts
as new code (its kernels are recompiled anyway).

Tests: tests/test_sources.py (a comment or docstring keeps the digest, a
changed constant or a front-end edit does as it should, timeseries/ counts).
"""
import ast
import hashlib
from pathlib import Path

#: The folder that holds the ``engine`` and ``timeseries`` packages.
PACKAGE_ROOT = Path(__file__).resolve().parent.parent
#: The packages whose modules a run's numbers come from.
RESULT_PACKAGES = ("engine", "timeseries")
#: Modules of those packages that only drive or time a run from the outside.
FRONT_ENDS = ("engine/cli.py", "engine/bench.py", "engine/breakdown.py",
              "engine/__main__.py")


def result_modules(root=PACKAGE_ROOT):
    """The source files behind a run's numbers, as sorted relative paths."""
    root = Path(root)
    found = []
    for package in RESULT_PACKAGES:
        found += [path.relative_to(root).as_posix()
                  for path in (root / package).rglob("*.py")
                  if "__pycache__" not in path.parts]
    return sorted(path for path in found if path not in FRONT_ENDS)


def _without_docstrings(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef,
                             ast.AsyncFunctionDef)):
            body = node.body
            if (body and isinstance(body[0], ast.Expr)
                    and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                # A docstring is a string constant as a body's first
                # statement; an empty body then gets ``pass`` so the text
                # stays valid Python.
                node.body = body[1:] or [ast.Pass()]
    return tree


def normalised_source(text):
    """The code of a module without its comments, docstrings and layout."""
    return ast.unparse(_without_docstrings(ast.parse(text)))


def results_digest(root=PACKAGE_ROOT):
    """SHA-256 (hex) over the names and normalised sources of
    ``result_modules``."""
    root = Path(root)
    digest = hashlib.sha256()
    for relative in result_modules(root):
        digest.update(relative.encode() + b"\0")
        digest.update(normalised_source((root / relative).read_text()).encode() + b"\0")
    return digest.hexdigest()
