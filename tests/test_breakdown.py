"""The breakdown of a step (engine/breakdown.py, ``engine bench --breakdown``).

No timing is asserted: the tests check that the phase kernels do the work of
the production force pass (the same pairs kept, the same solver iterations,
the same contacts), that the Newton histogram counts every iteration, that
the production state is left alone, and the operation counter.
"""
import math

import numba
import numpy as np
import pytest

from engine import Scene, System, specialise
from engine import breakdown
from engine.forces import sum_pair_forces


def test_fp_operations_counts_lanes_fmas_divisions_and_roots():
    llvm = "\n".join([
        "  %a = fadd double %x, %y",
        "  %b = fmul fast <4 x double> %u, %v",
        "  %c = fdiv double 1.000000e+00, %a",
        "  %d = call double @llvm.fma.f64(double %a, double %c, double %x)",
        "  %e = call <2 x double> @llvm.fma.v2f64(<2 x double> %p, <2 x double> %q, "
        "<2 x double> %r)",
        "  %f = call double @llvm.sqrt.f64(double %d)",
        "  %g = call double @llvm.floor.f64(double %d)",
        "  %h = fneg double %g",
        "  %i = fcmp olt double %h, %a",
    ])
    assert breakdown.fp_operations(llvm) == {"flops": 1 + 4 + 1 + 2 + 4 + 1,
                                             "divisions": 1, "square_roots": 1}


def _sheared(alpha):
    system = System.create(Scene(N=128, alpha=alpha, phi=0.66, gammadot=1e-3, seed=2))
    system.advance_steps(300)
    return system


@pytest.mark.slow
@pytest.mark.parametrize("alpha", [1.0, 1.5, 2.0])
def test_phase_kernels_do_the_work_of_the_force_pass(alpha):
    """``screening_pass`` keeps the pairs the force pass solves,
    ``geometry_pass`` makes its solver iterations and finds its contacts,
    and the histogram counts every iteration."""
    numba.set_num_threads(1)
    system = _sheared(alpha)
    variant = system.variant
    lam = system.pair_lam.copy()
    pairs = system._pairs(lam.copy())
    config = system._configuration()
    scratch = system._thread_scratch()
    args = (config, system._bodies, system._params)
    near = specialise.call(breakdown.screening_pass, pairs, *args, scratch,
                           variant.spheroid)
    contacts, iterations, _ = specialise.call(breakdown.geometry_pass, pairs, *args,
                                              scratch, variant.spheroid)
    forces = config._replace(force=np.zeros_like(config.force),
                             torque=np.zeros_like(config.torque))
    production = specialise.call(sum_pair_forces, system._pairs(lam.copy()), forces,
                                 system._bodies, system._params, scratch, variant.spheroid,
                                 variant.capped)
    assert iterations == production
    assert contacts == system.elastic_energy()[1] > 0
    assert contacts <= near <= pairs.first.shape[0]
    if variant.spheroid:
        counts = np.zeros((2, breakdown.HISTOGRAM_ITERATIONS + 1), dtype=np.int64)
        specialise.call(breakdown.solver_histogram, system._pairs(lam.copy()), *args,
                        counts, variant.spheroid)
        assert (counts * np.arange(counts.shape[1])).sum() == iterations
        assert counts[1].sum() == contacts
        assert counts.sum() <= near
    else:
        assert iterations == 0


@pytest.mark.slow
def test_measure_reports_every_phase_and_leaves_the_trajectory_alone():
    """The breakdown advances the system like ``advance_steps`` (the same
    state as a copy advanced by as many steps), and reports every phase."""
    numba.set_num_threads(1)
    system = _sheared(1.5)
    twin = System(system.scene, system.state())
    result = breakdown.measure(system, rounds=2, configurations=2, steps_between=20,
                               steps_per_rebuild=500.0, steps_per_sample=100)
    twin.advance_steps(system.step - twin.step)
    assert np.array_equal(system.pos, twin.pos) and np.array_equal(system.quat, twin.quat)
    phases = result["ns_per_particle_step"]
    for phase in ("screening", "solve", "assembly", "integration", "rest", "step",
                  "rebuild", "measurement", "total"):
        assert math.isfinite(phases[phase])
    assert result["solves_per_listed_pair"] > 0
    assert result["newton_iterations_per_solve"] >= 1
    limit = breakdown.estimate_limit(result, breakdown.operation_counts(),
                                     breakdown.integration_operations(True, True),
                                     3e9, True)
    assert limit["flops_per_particle_step"] > 0 and limit["scalar_limit_ns"] > 0
