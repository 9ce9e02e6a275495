"""Shared test settings.

- hypothesis: a profile sized for a 2-core CI machine;
- numba: one thread unless a test asks for more (the test systems are small,
  and idle worker threads only cost time on a shared machine);
- the table of worst values of the hard-case tests (tests/hard_report.py),
  gathered from pytest-xdist's workers when the tests run in several
  processes (docs/testing.md).
"""
import math
import os

import numba
import pytest
from hypothesis import settings

settings.register_profile("ci", max_examples=60, deadline=None)
settings.load_profile("ci")
numba.set_num_threads(1)


def pytest_sessionfinish(session):
    """On an xdist worker: hand the worst values to the controller."""
    import hard_report

    workeroutput = getattr(session.config, "workeroutput", None)
    if workeroutput is not None:
        workeroutput["hard_report"] = hard_report.as_items()


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    """On the xdist controller: take in a finished worker's worst values."""
    import hard_report

    hard_report.merge_items(getattr(node, "workeroutput", {}).get("hard_report", []))


def pytest_terminal_summary(terminalreporter):
    """Print the worst values the hard-case tests measured (and write them
    to ``$SHEARJAM_REPORT`` when set); see tests/hard_report.py."""
    import hard_report

    if not hard_report.WORST:
        return
    terminalreporter.section("hard cases: worst values measured"
                             + (" (full length)" if hard_report.FULL else " (scaled down)"))
    for (case, quantity), value in sorted(hard_report.WORST.items()):
        terminalreporter.write_line(f"{case:40s} {quantity:34s} {value:.3g}")
    path = hard_report.write_report()
    if path:
        terminalreporter.write_line(f"written to {path}")


#: The compiled variants of a step (``system.variant_of``: shape, cap and
#: integrator, each a literal flag and so one compilation of ``advance``,
#: ``evaluate_forces`` and the measurements; docs/engine.md) that the fast
#: tier's tests run: spheres and spheroids with Heun and Verlet, capped
#: spheroids with Heun (no fast test steps capped spheres or a capped Verlet
#: scene; a test that does compiles its variant itself). Ordered so that each
#: worker's share (every second entry) holds both schemes of a shape and
#: cap, whose kernels are largely shared: a worker then compiles them once,
#: rather than both workers at once before either has cached them.
VARIANT_SCENES = [dict(alpha=1.0, mu=math.inf, integrator="heun"),
                  dict(alpha=1.5, mu=math.inf, integrator="heun"),
                  dict(alpha=1.0, mu=math.inf, integrator="verlet"),
                  dict(alpha=1.5, mu=math.inf, integrator="verlet"),
                  dict(alpha=1.5, mu=0.1, integrator="heun")]


@pytest.fixture(scope="session", autouse=True)
def compile_this_workers_share_of_the_variants(request):
    """Under pytest-xdist (docs/testing.md): each worker first compiles its
    share of the variants into numba's disk cache, so that the workers split
    the compilation instead of both compiling what their first tests need;
    every later test loads them. A single process, or a session of a few
    tests, compiles as it goes."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if not worker or len(request.session.items) < 200:
        return  # one process, or a few tests: each compiles what it needs
    from engine import Scene, System, measure
    from engine.prepare import initial_state

    index, count = int(worker[2:]), int(os.environ["PYTEST_XDIST_WORKER_COUNT"])
    for fields in VARIANT_SCENES[index::count]:
        scene = Scene(N=64, phi=0.62, gammadot=1e-2, seed=1, **fields)
        system = System(scene, initial_state(scene, relax_overlaps=False))
        measure.Sampler(scene).sample(system.compile_kernels())
