"""Steady-state speed of the engine, in particle-steps per second.

Compilation and state preparation are excluded: each scene is prepared,
its kernels compiled (``System.compile_kernels``: the step and a neighbour
rebuild as the run makes them, renumbering included, which a warm-up
without a rebuild would leave to the timed loop), sheared through a
warm-up, and then timed over at least ``min_seconds`` of wall time.

The warm-up matters: the relaxed start has few contacts (at alpha = 2,
phi = 0.65, 4.7 per particle against 7.3 in the sheared steady state,
reached after a strain of about 0.4), and a spheroid pair in contact costs
about three times the solves of one apart. A bench of the first few hundred
steps overstates the spheroid speed by about 40 %.

With ``--breakdown`` the scene's step is then taken apart phase by phase
(``engine.breakdown``): nanoseconds per particle-step in the cheap pair
tests, the contact solve, the force and torque assembly, the integration,
the rest of the fused step, the neighbour rebuilds and the measurements,
the Newton iterations per solve, and the estimate of the least time the
CPU needs for the same work. It goes into the JSON line as ``breakdown``
and ``limit``, and as a table to standard error.
"""
import json
import os
import sys
import time

import numba
import numpy as np

from .scene import Scene
from .system import System

DEFAULT_ALPHAS = (1.0, 1.02, 2.0)


def team_wait_share(ticks, ticks_before=None):
    """Per task of a team (``System.team_ticks``, since ``ticks_before``
    when given), the share of its time spent waiting at barriers: a
    balanced team on threads of equal speed waits little. ``None`` where no
    team ran or the CPU has no cycle counter (``barrier.cycle_counter``)."""
    if ticks_before is not None and ticks.shape == ticks_before.shape:
        ticks = ticks - ticks_before
    if ticks.shape[0] == 0 or not np.all(ticks[:, 0] > 0):
        return None
    return [float(waited / total) for total, waited in ticks]


def bench_scene(scene, warmup_steps=200, min_seconds=3.0, threads=None,
                warmup_strain=0.0, breakdown=False, sample_interval=1e-3):
    """Time one scene after a warm-up of ``warmup_strain`` (and at least
    ``warmup_steps`` steps); returns a dict of the measured speed and
    context. With ``breakdown``, also the phases of a step and the limit
    (``engine.breakdown``; measurements amortised over a sample every
    ``sample_interval`` of strain)."""
    if threads is not None:
        numba.set_num_threads(threads)
    start = time.perf_counter()
    system = System.create(scene)
    prepared = time.perf_counter()
    system.compile_kernels()
    warmup_rebuilds = system.neighbour_rebuilds
    if scene.gammadot > 0.0 and warmup_strain > 0.0:
        warmup_steps = max(warmup_steps, system.steps_for_strain(warmup_strain))
    system.advance_steps(warmup_steps)
    warmed = time.perf_counter()
    steps = 0
    chunk = 100
    iterations_before = system.solver_iterations
    evaluations_before = system.force_evaluations
    rebuilds_before = system.neighbour_rebuilds
    rebuild_seconds_before = system.rebuild_seconds
    team_ticks_before = system.team_ticks.copy()
    t0 = time.perf_counter()
    while True:
        system.advance_steps(chunk)
        steps += chunk
        elapsed = time.perf_counter() - t0
        if elapsed >= min_seconds:
            break
        chunk = min(2 * chunk, 20000)
    _, contacts = system.elastic_energy()
    evaluations = system.force_evaluations - evaluations_before
    rebuilds = system.neighbour_rebuilds - rebuilds_before
    result = {
        "alpha": scene.alpha, "N": scene.N, "phi": scene.phi,
        "gammadot": scene.gammadot, "integrator": scene.integrator,
        "contact_tolerance": scene.contact_tolerance, "dt": scene.dt,
        "threads": numba.get_num_threads(),
        "particle_steps_per_second": scene.N * steps / elapsed,
        "steps": steps, "timed_seconds": elapsed,
        "prepare_seconds": prepared - start, "warmup_seconds": warmed - prepared,
        "warmup_steps": warmup_steps,
        "warmup_strain": warmup_steps * scene.gammadot * scene.dt,
        "contacts_per_particle": 2.0 * contacts / scene.N,
        "pairs_listed_per_particle": system.pair_count() / scene.N,
        "steps_per_neighbour_rebuild": steps / max(1, rebuilds),
        "neighbour_rebuild_fraction": (
            (system.rebuild_seconds - rebuild_seconds_before) / elapsed),
        "solver_iterations_per_pair_evaluation": (
            (system.solver_iterations - iterations_before)
            / max(1, evaluations * system.pair_count())),
        "team_wait_share": team_wait_share(system.team_ticks, team_ticks_before),
    }
    if breakdown:
        from . import breakdown as phases
        # Rebuilds are rare (one in 600-3000 steps): counted over the warm-up
        # and the timed steps together.
        all_rebuilds = system.neighbour_rebuilds - warmup_rebuilds
        steps_per_rebuild = (warmup_steps + steps) / max(1, all_rebuilds)
        steps_per_sample = (max(1, round(sample_interval / (scene.gammadot * scene.dt)))
                            if scene.gammadot > 0.0 else None)
        measured = phases.measure(system, steps_per_rebuild=steps_per_rebuild,
                                  steps_per_sample=steps_per_sample)
        measured["sample_interval"] = sample_interval
        result["breakdown"] = measured
        integration = phases.integration_operations(system.variant.spheroid,
                                                    system.variant.heun)
        result["limit"] = phases.estimate_limit(measured, phases.operation_counts(),
                                                integration, phases.clock_hz(),
                                                system.variant.spheroid)
    return result


PHASES = ("screening", "solve", "assembly", "integration", "rest", "step", "rebuild",
          "total", "measurement")


def breakdown_table(results):
    """The breakdowns of ``results`` (``bench_scene`` dicts) as a text table:
    one column per scene, ns per particle-step per phase, the solver's
    counts and the limit."""
    rows = [("alpha", [f"{r['alpha']:g}" for r in results])]
    for phase in PHASES:
        rows.append((phase, [
            f"{r['breakdown']['ns_per_particle_step'].get(phase, float('nan')):.1f}"
            for r in results]))
    for key, label in (("listed_pairs_per_particle", "listed pairs / particle"),
                       ("contacts_per_listed_pair", "contacts / listed pair"),
                       ("solves_per_listed_pair", "solves / listed pair"),
                       ("newton_iterations_per_solve", "Newton iterations / solve")):
        rows.append((label, [f"{r['breakdown'][key]:.3g}" for r in results]))
    for key, label in (("flops_per_particle_step", "flops / particle-step"),
                       ("scalar_limit_ns", "limit, scalar (ns)"),
                       ("vector_limit_ns", "limit, 256-bit vectors (ns)"),
                       ("l2_limit_ns", "bytes at L2 speed (ns)"),
                       ("measured_over_scalar_limit", "step / scalar limit"),
                       ("clock_ghz", "clock (GHz)")):
        rows.append((label, [f"{r['limit'][key]:.3g}" for r in results]))
    width = max(len(label) for label, _ in rows)
    lines = [f"{label:<{width}}  " + "  ".join(f"{cell:>9}" for cell in cells)
             for label, cells in rows]
    histogram = ["Newton iterations per solve (share of solves, apart / contact):"]
    for r in results:
        counts = r["breakdown"]["newton_histogram"]
        apart, contact = np.array(counts["apart"]), np.array(counts["contact"])
        total = apart.sum() + contact.sum()
        if total == 0:
            continue
        cells = [f"{n}: {apart[n] / total:.3f}/{contact[n] / total:.3f}"
                 for n in range(apart.shape[0]) if apart[n] + contact[n] > 0]
        histogram.append(f"  alpha {r['alpha']:g}: " + ", ".join(cells))
    return "\n".join(lines + histogram)


def main(args):
    alphas = args.alpha or DEFAULT_ALPHAS
    breakdown = getattr(args, "breakdown", False)
    if breakdown and args.threads not in (None, 1):
        print("bench: --breakdown times one thread (--threads 1)", file=sys.stderr)
        return 2
    results = []
    for alpha in alphas:
        scene = Scene(N=args.N, alpha=alpha, phi=args.phi, gammadot=args.gammadot,
                      integrator=args.integrator, dt=args.dt,
                      contact_tolerance=args.contact_tolerance, seed=args.seed)
        if args.warmup_strain > 0.0:
            print(f"bench: alpha {alpha}: warming up through strain {args.warmup_strain:g} "
                  f"(--warmup-strain)", file=sys.stderr, flush=True)
        result = bench_scene(scene, warmup_steps=args.warmup_steps,
                             min_seconds=args.seconds,
                             threads=1 if breakdown else args.threads,
                             warmup_strain=args.warmup_strain, breakdown=breakdown,
                             sample_interval=getattr(args, "sample_interval", 1e-3))
        result["numba_version"] = numba.__version__
        result["cpu_count"] = os.cpu_count()
        print(json.dumps(result), flush=True)
        sys.stdout.flush()
        results.append(result)
    if breakdown:
        print(breakdown_table(results), file=sys.stderr, flush=True)
    return 0
