"""Steady-state speed of the engine, in particle-steps per second.

Compilation and state preparation are excluded: each scene is prepared,
advanced through a warm-up (which also compiles), and then timed over a
fixed number of steps or at least ``min_seconds`` of wall time.
"""
import json
import os
import sys
import time

import numba

from .scene import Scene
from .system import System

DEFAULT_ALPHAS = (1.0, 1.02, 2.0)


def bench_scene(scene, warmup_steps=200, min_seconds=3.0, threads=None):
    """Time one scene; returns a dict of the measured speed and context."""
    if threads is not None:
        numba.set_num_threads(threads)
    start = time.perf_counter()
    system = System.create(scene)
    prepared = time.perf_counter()
    system.advance_steps(warmup_steps)
    warmed = time.perf_counter()
    steps = 0
    chunk = 100
    iterations_before = system.solver_iterations
    evaluations_before = system.force_evaluations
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
    return {
        "alpha": scene.alpha, "N": scene.N, "phi": scene.phi,
        "gammadot": scene.gammadot, "integrator": scene.integrator,
        "contact_tolerance": scene.contact_tolerance, "dt": scene.dt,
        "threads": numba.get_num_threads(),
        "particle_steps_per_second": scene.N * steps / elapsed,
        "steps": steps, "timed_seconds": elapsed,
        "prepare_seconds": prepared - start, "warmup_seconds": warmed - prepared,
        "contacts_per_particle": 2.0 * contacts / scene.N,
        "pairs_listed_per_particle": system.pair_count() / scene.N,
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
        result = bench_scene(scene, warmup_steps=args.warmup_steps,
                             min_seconds=args.seconds, threads=args.threads)
        result["numba_version"] = numba.__version__
        result["cpu_count"] = os.cpu_count()
        print(json.dumps(result), flush=True)
        sys.stdout.flush()
    return 0
