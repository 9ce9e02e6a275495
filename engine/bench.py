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
"""
import json
import os
import sys
import time

import numba

from .scene import Scene
from .system import System

DEFAULT_ALPHAS = (1.0, 1.02, 2.0)


def bench_scene(scene, warmup_steps=200, min_seconds=3.0, threads=None,
                warmup_strain=0.0):
    """Time one scene after a warm-up of ``warmup_strain`` (and at least
    ``warmup_steps`` steps); returns a dict of the measured speed and
    context."""
    if threads is not None:
        numba.set_num_threads(threads)
    start = time.perf_counter()
    system = System.create(scene)
    prepared = time.perf_counter()
    system.compile_kernels()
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
    return {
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
    }


def main(args):
    alphas = args.alpha or DEFAULT_ALPHAS
    for alpha in alphas:
        scene = Scene(N=args.N, alpha=alpha, phi=args.phi, gammadot=args.gammadot,
                      integrator=args.integrator, dt=args.dt,
                      contact_tolerance=args.contact_tolerance, seed=args.seed)
        if args.warmup_strain > 0.0:
            print(f"bench: alpha {alpha}: warming up through strain {args.warmup_strain:g} "
                  f"(--warmup-strain)", file=sys.stderr, flush=True)
        result = bench_scene(scene, warmup_steps=args.warmup_steps,
                             min_seconds=args.seconds, threads=args.threads,
                             warmup_strain=args.warmup_strain)
        result["numba_version"] = numba.__version__
        result["cpu_count"] = os.cpu_count()
        print(json.dumps(result), flush=True)
        sys.stdout.flush()
    return 0
