# Results follow code: the package code behind each output (a change of the
# engine's source reruns the runs; editing analysis/ or a figure's module
# reruns what is made from it).

import glob
import os


def package_sources(package):
    """The Python files of one of the project's packages (engine, analysis,
    figures, timeseries)."""
    return sorted(glob.glob(os.path.join(workflow.basedir, package, "*.py")))


def _engine_source_hash():
    """engine.sources.results_digest(): the digest of the code a run's numbers
    come from (the engine's and timeseries/' modules without comments and
    docstrings), the code version a run file and a checkpoint record. The
    module is loaded from its file alone: importing the engine package would
    import numba here."""
    import importlib.util

    path = os.path.join(workflow.basedir, "engine", "sources.py")
    spec = importlib.util.spec_from_file_location("_shearjam_engine_sources", path)
    loaded = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(loaded)
    return loaded.results_digest(workflow.basedir)


#: A param of every simulation job: a change of the code behind a run's
#: numbers reruns the runs (Snakemake's params trigger); a comment does not.
ENGINE_SOURCE = _engine_source_hash()
#: An input of every analysis job: editing analysis/ reruns the datasets.
# analysis/ reads the blocking errors of timeseries/ (analysis.accuracy).
ANALYSIS_SOURCES = package_sources("analysis") + package_sources("timeseries")


def figure_sources(wildcards):
    """The code that draws a figure: its module, the figures' shared modules
    (the style, and the design facts of figures/spec.py that figs 2-4, 7-10
    draw from), and analysis/ (figures/common.py uses analysis.aggregate)."""
    shared = [path for path in package_sources("figures")
              if os.path.basename(path) in ("__init__.py", "__main__.py", "common.py",
                                            "spec.py")]
    own = os.path.join(workflow.basedir, "figures", f"{wildcards.figure}.py")
    return [own] + shared + ANALYSIS_SOURCES
