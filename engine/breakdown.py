"""Where the time of a step goes: the phases of a step timed one by one
(``python -m engine bench --breakdown``; docs/performance.md, "Breakdown of a
step").

A step is one compiled call (``integrate.advance``) whose force pass fuses
the cheap pair tests, the contact solve and the force terms in one loop, so
timers inside it would slow the kernels they time. The production kernels
are therefore left as they are, and the phases are timed from Python, each
by a kernel of its own that is compiled only when a breakdown is asked for
and is built from the production pieces (the inline pair helpers of
``engine.forces``, its window of spheroid solves, the integrator's block
kernels). Each
kernel does a little more than the one before, on the same state, so that
the differences are the phases (ns per particle-step, one thread; the sums
run over the configurations a step evaluates forces at, each from the warm
starts it has in a run: Heun's start, with those of the last pass, and its
predicted state, with those of the first pass; velocity Verlet's new
positions):

    screening    = sum t(screening_pass) / N
    solve        = sum [t(geometry_pass) - t(screening_pass)] / N
    assembly     = sum [t(force pass) - t(geometry_pass)] / N
    integration  = t(integration_pass) / N
    rest         = t(step) - screening - solve - assembly - integration
    rebuild      = t(neighbour rebuild) / (N steps per rebuild)
    measurement  = t(one sample of every group) / (N steps per sample)

``force pass`` is the production pass (``forces.sum_pair_forces``: one block
on one thread), ``step`` the production step (``System.advance_steps``
timed over runs of steps without a rebuild). ``solve`` holds the
Perram–Wertheim solves (for spheres the closed form) and the mispredicted
branches of the pair loop on whether a pair is near; ``assembly`` the
dissipative force, the force and torque terms and their sums; ``rest`` what
the fused step costs beyond its parts (the parallel loops' launch, the
rebuild test, the cache traffic between the passes). A kernel restarts from
the same warm starts each time (``pairs.lam`` restored): every timing sees
the solver's work of a step. Each kernel is timed in rounds, the kernels
interleaved, and the fastest call of each counts (a shared machine's noise
only adds); the call's own cost (unboxing the records) is measured with
``call_overhead`` and taken off. Every time is the process's CPU time
(``time.process_time_ns``: on one thread, the time the work had a core), so
that the waits of a loaded machine are not counted; what other processes
cost through the shared caches still is.

``solver_histogram`` counts the Newton iterations of every solve (of the
pairs that pass the cheap tests), split by whether the pair is in contact
(solved to convergence) or was proved apart early (``F(lam) >= 1``).

The kernels here are compiled afresh by every breakdown (``cache=False``):
this module is a front end, outside the digest that stamps numba's cache
(``engine.sources``), so a cached kernel of it could outlive an edit; the
production kernels they call come from the cache as usual.

``operation_counts`` counts the floating-point operations of the pair work
in the optimised LLVM IR of the engine's own helpers, and ``estimate_limit``
sets them, with the bytes a pair and a particle move, against this CPU's
peak (docs/performance.md says how).
"""
import re
import time

import numpy as np
from numba import literally

from . import specialise
from .contact import (_contact_function_curvature, _contact_function_slope,
                      _contact_function_value, sphere_contact)
from .box import advance_offset
from .forces import (PAIR_WINDOW, contact_force_torques, new_pair_window, pair_contact,
                     pair_separation, solve_pair_window, sum_pair_forces, window_geometry)
from .integrate import heun_correct, heun_predict, verlet_first_half, verlet_second_half
from .jit import kernel
from .records import Configuration, Params

#: Timing rounds per configuration, and the configurations (each the
#: state ``STEPS_BETWEEN_CONFIGURATIONS`` production steps after the last).
ROUNDS = 15
CONFIGURATIONS = 4
STEPS_BETWEEN_CONFIGURATIONS = 200
#: Wall time of one timed run of production steps (the step count follows).
STEP_RUN_SECONDS = 0.02
#: Most Newton iterations the histogram tells apart (more count as this).
HISTOGRAM_ITERATIONS = 16


@kernel(cache=False)
def call_overhead(pairs, config, bodies, params, scratch, spheroid):
    """Nothing: the cost of a call from Python with these records."""
    return 0


@kernel(cache=False)
def screening_pass(pairs, config, bodies, params, scratch, spheroid):
    """The cheap tests of every listed pair as the force pass makes them
    (``forces.pair_separation``: the Lees–Edwards minimum image, the bounding
    spheres and, for spheroids, the centre-line plane), in a loop without
    branches. Returns the number of pairs that may touch."""
    spheroid = literally(spheroid)
    first, partner = pairs.first, pairs.partner
    pos, axis, offset = config.pos, config.axis, config.offset
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    box_length = params.box_length
    near = 0
    for k in range(first.shape[0]):
        near += pair_separation(k, first, partner, pos, axis, semi_major, semi_minor,
                                box_length, offset, spheroid)[4]
    return near


@kernel(cache=False)
def geometry_pass(pairs, config, bodies, params, scratch, spheroid):
    """``screening_pass`` and the contact geometry of the pairs the force pass
    solves, as it solves them (spheroids: ``forces.solve_pair_window``,
    window by window; spheres: ``forces.pair_contact``, with its branch on
    contact; both update ``pairs.lam``), without the force terms: the sum
    of ``delta``'s gradient and arm of every contact is returned with the
    contacts and the solver iterations, so that none of it is left out."""
    spheroid = literally(spheroid)
    first, partner, pair_lam = pairs.first, pairs.partner, pairs.lam
    pos, axis, offset = config.pos, config.axis, config.offset
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    n = pos.shape[0]
    count = first.shape[0]
    contacts = 0
    iterations = 0
    checksum = 0.0
    if spheroid:
        lanes = new_pair_window()
        window, result, outcome = lanes.columns, lanes.result, lanes.outcome
        for window_start in range(0, count, PAIR_WINDOW):
            solves, _ = solve_pair_window((window_start, min(window_start + PAIR_WINDOW, count)),
                                          n, False, pairs, config, bodies, params, scratch,
                                          lanes)
            for m in range(solves):
                geometry = window_geometry(m, window, result, outcome)
                iterations += geometry[11]
                contacts += geometry[0] < 1.0
                checksum += _contact_sum(geometry)
        return contacts, iterations, checksum
    for k in range(count):
        geometry = pair_contact(k, first, partner, pos, axis, semi_major, semi_minor,
                                pair_lam, params, offset, spheroid)
        iterations += geometry[11]
        contacts += geometry[0] < 1.0
        checksum += _contact_sum(geometry)
    return contacts, iterations, checksum


@kernel(inline="always")
def _contact_sum(geometry):
    """The sum of the gradient and the arm of a pair in contact (0 for one
    apart), which keeps ``geometry_pass`` from leaving them out."""
    total = (geometry[1] + geometry[2] + geometry[3] + geometry[4] + geometry[5]
             + geometry[6])
    return total if geometry[0] < 1.0 else 0.0


@kernel(cache=False)
def solver_histogram(pairs, config, bodies, params, counts, spheroid):
    """``counts[c, n] += 1`` for every solve of ``n`` Newton iterations
    (``n >= counts.shape[1] - 1`` in the last column), ``c = 1`` for a pair
    in contact, 0 for one proved apart early; pairs the cheap tests settle
    are not solved and not counted."""
    spheroid = literally(spheroid)
    first, partner, pair_lam = pairs.first, pairs.partner, pairs.lam
    pos, axis, offset = config.pos, config.axis, config.offset
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    last = counts.shape[1] - 1
    for k in range(first.shape[0]):
        near = pair_separation(k, first, partner, pos, axis, semi_major, semi_minor,
                               params.box_length, offset, spheroid)[4]
        if near:
            geometry = pair_contact(k, first, partner, pos, axis, semi_major, semi_minor,
                                    pair_lam, params, offset, spheroid)
            in_contact = 1 if geometry[0] < 1.0 else 0
            counts[in_contact, min(geometry[11], last)] += 1


@kernel(cache=False)
def integration_pass(now, predicted, bodies, params, scratch, build_pos, spheroid, heun):
    """The integrator's work of one step on every block of ``scratch.bounds``
    (the production block kernels): Heun's predictor and corrector, or
    velocity Verlet's drift and kick; ``now`` (a copy: it is moved) and
    ``predicted`` as in ``integrate.advance``."""
    spheroid, heun = literally(spheroid), literally(heun)
    for task in range(scratch.bounds.shape[0] - 1):
        block = np.uint64(task)
        if heun:
            heun_predict(block, now, predicted, bodies, params, scratch, spheroid)
            heun_correct(block, now, predicted, bodies, params, scratch, build_pos, spheroid)
        else:
            verlet_first_half(block, now, predicted, bodies, params, scratch, build_pos,
                              spheroid)
            verlet_second_half(block, now, bodies, params, scratch, spheroid)


@kernel(cache=False)
def predict_pass(now, predicted, bodies, params, scratch, build_pos, spheroid, heun):
    """The first half of a step on every block (``now``, a copy, holds the
    forces at the start): Heun's predictor into ``predicted``, or velocity
    Verlet's drift (``now`` moved, predicted velocities into
    ``predicted``)."""
    spheroid, heun = literally(spheroid), literally(heun)
    for task in range(scratch.bounds.shape[0] - 1):
        block = np.uint64(task)
        if heun:
            heun_predict(block, now, predicted, bodies, params, scratch, spheroid)
        else:
            verlet_first_half(block, now, predicted, bodies, params, scratch, build_pos,
                              spheroid)


def _step_configurations(system, pairs, config, scratch):
    """The configurations a step's force passes see, each with the warm
    starts it starts from: Heun's start (the warm starts of the last pass)
    and its predicted state (those of the first pass); velocity Verlet's new
    positions with the predicted velocities. Made on copies with the
    production kernels; ``pairs.lam`` is left as it came."""
    variant, params, bodies = system.variant, system._params, system._bodies
    lam0 = pairs.lam.copy()
    moved = _copy_configuration(config)
    predicted = Configuration(scratch.pos_p, scratch.vel_p, scratch.omega_p,
                              scratch.quat_p, scratch.axis_p, scratch.force_p,
                              scratch.torque_p, config.offset, config.strain)
    offset_next = advance_offset(config.offset, params.gammadot, params.box_length,
                                 params.dt)
    strain_next = config.strain + params.gammadot * params.dt
    if variant.heun:
        specialise.call(sum_pair_forces, pairs, moved, bodies, params, scratch,
                        variant.spheroid, variant.capped)
        lam1 = pairs.lam.copy()
        specialise.call(predict_pass, moved, predicted, bodies, params, scratch,
                        pairs.build_pos, variant.spheroid, variant.heun)
        second = _copy_configuration(predicted)._replace(offset=offset_next,
                                                         strain=strain_next)
        pairs.lam[:] = lam0
        return [(lam0, config), (lam1, second)]
    specialise.call(predict_pass, moved, predicted, bodies, params, scratch,
                    pairs.build_pos, variant.spheroid, variant.heun)
    second = moved._replace(vel=predicted.vel.copy(), omega=predicted.omega.copy(),
                            offset=offset_next, strain=strain_next)
    return [(lam0, second)]


def _copy_configuration(config):
    return config._replace(**{name: getattr(config, name).copy()
                              for name in ("pos", "vel", "omega", "quat", "axis", "force",
                                           "torque")})


def measure(system, rounds=ROUNDS, configurations=CONFIGURATIONS,
            steps_between=STEPS_BETWEEN_CONFIGURATIONS, steps_per_rebuild=None,
            steps_per_sample=None):
    """The breakdown of a step of ``system`` (one thread; the system is
    advanced, by ``configurations * steps_between`` steps and the timed
    runs). Returns a dict: ``ns_per_particle_step`` per phase (module
    docstring; ``rebuild`` with ``steps_per_rebuild``, ``measurement`` with
    ``steps_per_sample`` when given), the raw kernel times in ns, the
    solver's histogram and counts per listed pair and evaluation."""
    import numba

    from .measure import GROUPS, Sampler
    from .system import System

    if numba.get_num_threads() != 1:
        raise ValueError("breakdown: the phases are timed on one thread (--threads 1)")
    scene, variant = system.scene, system.variant
    n = scene.N
    evaluations = 2 if variant.heun else 1
    spheroid = variant.spheroid
    totals = {name: [] for name in ("overhead", "screening", "geometry", "forces",
                                    "integration")}
    step_ns = []
    counts = np.zeros((2, HISTOGRAM_ITERATIONS + 1), dtype=np.int64)
    listed = near = contacts = 0
    entries = {}
    # The production step over runs of about STEP_RUN_SECONDS.
    started = time.process_time()
    system.advance_steps(20)
    per_step = (time.process_time() - started) / 20
    step_run = max(5, int(STEP_RUN_SECONDS / per_step))
    for _ in range(configurations):
        system.advance_steps(steps_between)
        for _ in range(3):
            rebuilds = system.neighbour_rebuilds
            started = time.process_time_ns()
            system.advance_steps(step_run)
            elapsed = time.process_time_ns() - started
            if system.neighbour_rebuilds == rebuilds:
                step_ns.append(elapsed / step_run)
        pairs = system._pairs(system.pair_lam.copy())
        config = system._configuration()
        scratch = system._thread_scratch()
        bodies, params = system._bodies, system._params
        evaluated = _step_configurations(system, pairs, config, scratch)
        moved = _copy_configuration(config)
        predicted = Configuration(scratch.pos_p, scratch.vel_p, scratch.omega_p,
                                  scratch.quat_p, scratch.axis_p, scratch.force_p,
                                  scratch.torque_p, config.offset, config.strain)
        calls = [("overhead", call_overhead, (pairs, config, bodies, params, scratch,
                                              spheroid), None)]
        for lam, where in evaluated:
            forces = where._replace(force=np.zeros_like(where.force),
                                    torque=np.zeros_like(where.torque))
            calls += [
                ("screening", screening_pass, (pairs, where, bodies, params, scratch,
                                               spheroid), lam),
                ("geometry", geometry_pass, (pairs, where, bodies, params, scratch,
                                             spheroid), lam),
                ("forces", sum_pair_forces, (pairs, forces, bodies, params, scratch,
                                             spheroid, variant.capped), lam)]
        calls.append(("integration", integration_pass,
                      (moved, predicted, bodies, params, scratch, pairs.build_pos,
                       spheroid, variant.heun), None))
        best = [np.inf] * len(calls)
        for _ in range(rounds):
            for c, (name, function, args, lam) in enumerate(calls):
                entry = entries.get(name)
                if entry is None:
                    entry = entries[name] = specialise.entry_point(function, *args)
                if lam is not None:
                    pairs.lam[:] = lam
                started = time.process_time_ns()
                entry(*args)
                best[c] = min(best[c], time.process_time_ns() - started)
        step_total = {name: 0.0 for name in totals}
        for (name, _, _, _), value in zip(calls, best):
            step_total[name] += value
        for name in totals:
            totals[name].append(step_total[name])
        for lam, where in evaluated:
            listed += pairs.first.shape[0]
            pairs.lam[:] = lam
            near += specialise.call(screening_pass, pairs, where, bodies, params, scratch,
                                    spheroid)
            pairs.lam[:] = lam
            contacts += specialise.call(geometry_pass, pairs, where, bodies, params,
                                        scratch, spheroid)[0]
            if spheroid:
                pairs.lam[:] = lam
                specialise.call(solver_histogram, pairs, where, bodies, params, counts,
                                spheroid)
    t = {name: float(np.mean(values)) for name, values in totals.items()}
    overhead = t["overhead"]
    # every kernel's time less one call's cost, once per evaluation of a step
    screening = t["screening"] - evaluations * overhead
    geometry = t["geometry"] - evaluations * overhead
    forces = t["forces"] - evaluations * overhead
    integration = t["integration"] - overhead
    step = float(np.median(step_ns)) if step_ns else float("nan")
    phases = {
        "screening": screening / n,
        "solve": (geometry - screening) / n,
        "assembly": (forces - geometry) / n,
        "integration": integration / n,
    }
    phases["rest"] = step / n - sum(phases.values())
    phases["step"] = step / n
    # A neighbour rebuild, timed on a copy.
    copy = System(scene, system.state())
    rebuild_ns = np.inf
    for _ in range(3):
        started = time.process_time_ns()
        copy.rebuild_neighbours(renumber=copy.renumbers)
        rebuild_ns = min(rebuild_ns, time.process_time_ns() - started)
    sampler = Sampler(scene, GROUPS)
    sampler.sample(system)
    sample_ns = np.inf
    for _ in range(5):
        started = time.process_time_ns()
        sampler.sample(system)
        sample_ns = min(sample_ns, time.process_time_ns() - started)
    if steps_per_rebuild:
        phases["rebuild"] = rebuild_ns / (n * steps_per_rebuild)
    if steps_per_sample:
        phases["measurement"] = sample_ns / (n * steps_per_sample)
    phases["total"] = phases["step"] + phases.get("rebuild", 0.0)
    solves = int(counts.sum())
    iterations = int((counts * np.arange(counts.shape[1])).sum())
    evaluated = listed  # listed pairs summed over the evaluations
    return {
        "ns_per_particle_step": phases,
        "kernel_ns": {"call_overhead": overhead, "screening_pass": t["screening"],
                      "geometry_pass": t["geometry"], "force_pass": t["forces"],
                      "integration_pass": t["integration"], "step": step,
                      "rebuild": float(rebuild_ns), "sample": float(sample_ns)},
        "evaluations_per_step": evaluations,
        "steps_per_rebuild": steps_per_rebuild,
        "steps_per_sample": steps_per_sample,
        "listed_pairs_per_particle": evaluated / (configurations * evaluations * n),
        "near_per_listed_pair": near / max(1, evaluated),
        "contacts_per_listed_pair": contacts / max(1, evaluated),
        "solves_per_listed_pair": solves / max(1, evaluated),
        "newton_iterations_per_solve": iterations / max(1, solves),
        "newton_histogram": {"apart": counts[0].tolist(), "contact": counts[1].tolist()},
        "configurations": configurations, "rounds": rounds,
    }


# -- The limit: operations and bytes against the CPU's peak ------------------------

#: Floating-point operations of the parts of a solve that the probes below
#: do not cover, counted by hand from ``contact.spheroid_contact``: the
#: pair's constants (``b_k^2``, ``e_k``, ``u_i . u_j``: 11), a Newton step
#: (``-F'/F''``, the trial point: 3 and one division), and the result of a
#: contact (``sqrt``, ``g = w / delta``, gradient and arm: 17, one
#: division, one square root); and the twelve additions of a contact's
#: terms to the totals of its two particles (``forces.block_forces``).
SOLVE_SETUP_FLOPS = 11
NEWTON_STEP_FLOPS = 3
CONTACT_RESULT_FLOPS = 17
ACCUMULATION_FLOPS = 12

#: Bytes a listed pair reads (two indices, two positions, two bounding
#: radii; spheroids also two axes, two minor semi-axes and the warm start,
#: which is written back), and the bytes a contact adds (two velocities and
#: angular velocities read, two force and torque totals read and written).
PAIR_BYTES_SPHERES = 2 * 8 + 2 * 24 + 2 * 8
PAIR_BYTES_SPHEROIDS = PAIR_BYTES_SPHERES + 2 * 24 + 2 * 8 + 2 * 8
CONTACT_BYTES = 4 * 24 + 2 * 4 * 24


@kernel(cache=False)
def _separation_probe(pos, axis, semi_major, semi_minor, box_length, offset):
    first = np.zeros(1, dtype=np.int64)
    partner = np.ones(1, dtype=np.int64)
    sphere = pair_separation(0, first, partner, pos, axis, semi_major, semi_minor,
                             box_length, offset, False)
    return sphere


@kernel(cache=False)
def _spheroid_separation_probe(pos, axis, semi_major, semi_minor, box_length, offset):
    first = np.zeros(1, dtype=np.int64)
    partner = np.ones(1, dtype=np.int64)
    return pair_separation(0, first, partner, pos, axis, semi_major, semi_minor,
                           box_length, offset, True)


@kernel(cache=False)
def _sphere_probe(r, radius_i, radius_j):
    return sphere_contact(r, radius_i, radius_j)


@kernel(cache=False)
def _value_probe(lam, r, pair):
    return _contact_function_value(lam, r, pair)


@kernel(cache=False)
def _slope_probe(lam, h, x, pair):
    return _contact_function_slope(lam, h, x, pair)


@kernel(cache=False)
def _curvature_probe(lam, h, dh, s, pair, g):
    return _contact_function_curvature(lam, h, dh, s, pair, g)


@kernel(cache=False)
def _force_probe(geometry, vel, omega, shear_velocity, params):
    return contact_force_torques(0, 1, geometry, vel, omega, shear_velocity, params, False)


@kernel(cache=False)
def _add_chain(count, x):
    """``count`` dependent additions (no reassociation: one after the other)."""
    total = 0.0
    for _ in range(count):
        total += x
    return total


_OPERATION = re.compile(r"= (fadd|fsub|fmul|fdiv)\b[^<\n]*?(?:<(\d+) x double>|double)")
_INTRINSIC = re.compile(r"call [^@\n]*@llvm\.(fma|sqrt|floor)\.(?:v(\d+))?f64")


def fp_operations(llvm):
    """Floating-point operations in LLVM IR: ``{"flops", "divisions",
    "square_roots"}``, every lane of a vector operation counted, an FMA as
    two flops, a division or a square root as one flop (and counted apart:
    they have a unit of their own), ``floor`` not counted."""
    flops = divisions = roots = 0
    for kind, lanes in _OPERATION.findall(llvm):
        lanes = int(lanes or 1)
        flops += lanes
        divisions += lanes if kind == "fdiv" else 0
    for kind, lanes in _INTRINSIC.findall(llvm):
        lanes = int(lanes or 1)
        if kind == "fma":
            flops += 2 * lanes
        elif kind == "sqrt":
            flops += lanes
            roots += lanes
    return {"flops": flops, "divisions": divisions, "square_roots": roots}


def _probe_operations(probe, *args):
    probe(*args)
    return fp_operations(probe.inspect_llvm(probe.signatures[0]))


def operation_counts():
    """Floating-point operations of one call of each piece of the pair work,
    counted in the optimised LLVM IR of the engine's own helpers (each
    compiled inside a probe, as it is inlined in the force pass; the loop of
    the solve is counted per piece): the cheap tests of a sphere and a
    spheroid pair, ``F`` (a 2x2 solve), ``F'``, ``F''`` (a second solve),
    the contact force and torques; plus the hand counts above."""
    pos = np.array([[0.0, 0.0, 0.0], [0.9, 0.1, 0.2]])
    axis = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    semi = np.array([0.5, 0.5])
    pair = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.25, 0.16, 0.5, 0.4, 0.1)
    r = (0.9, 0.1, 0.2)
    g = (0.2, 0.3, 0.1)
    geometry = (0.9, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.9, 0.1, 0.2, 0.0, 3)
    params = Params(dt=0.1, box_length=10.0, gammadot=1e-4, k_e=1.0, k_d=1.0, mu=np.inf,
                    tolerance=1e-10, skin=0.2, rebuild_margin=0.02)
    velocities = np.ones((2, 3))
    counts = {
        "separation_spheres": _probe_operations(_separation_probe, pos, axis, semi, semi,
                                                10.0, 0.5),
        "separation_spheroids": _probe_operations(_spheroid_separation_probe, pos, axis,
                                                  semi, semi, 10.0, 0.5),
        "sphere_contact": _probe_operations(_sphere_probe, r, 0.5, 0.7),
        "value": _probe_operations(_value_probe, 0.5, r, pair),
        "slope": _probe_operations(_slope_probe, 0.5, 1.0, r, pair),
        "curvature": _probe_operations(_curvature_probe, 0.5, 1.0, 0.1, r, pair, g),
        "force": _probe_operations(_force_probe, geometry, velocities, velocities, 0.01,
                                   params),
    }
    # The probes divide by the box edge once per call; the pair loop does it
    # once (``box.minimum_image``: hoisted out of the loop).
    for name in ("separation_spheres", "separation_spheroids"):
        counts[name]["flops"] -= 1
        counts[name]["divisions"] -= 1
    return counts


def clock_hz(count=200_000_000):
    """The core's clock, from a chain of dependent float64 additions at 3
    cycles each (the FADD latency of AMD Zen 3 and 4 and of recent Intel
    cores)."""
    _add_chain(1000, 1.0)
    started = time.process_time()
    _add_chain(count, 1.0)
    return 3.0 * count / (time.process_time() - started)


#: The CPU's units, per core and cycle (AMD Zen 4, as on the machine of
#: docs/performance.md; Agner Fog's instruction tables): two FMA pipes, so 4
#: float64 flops a cycle in scalar code and 16 with 256-bit vectors
#: (AVX-512 runs on the same 256-bit units); a scalar division every
#: ``DIVISION_CYCLES`` and a square root every ``SQUARE_ROOT_CYCLES``; about
#: ``L2_BYTES_PER_CYCLE`` from the L2 cache, which holds an ``N = 1024``
#: scene.
SCALAR_FLOPS_PER_CYCLE = 4
VECTOR_FLOPS_PER_CYCLE = 16
DIVISION_CYCLES = 5
SQUARE_ROOT_CYCLES = 9
L2_BYTES_PER_CYCLE = 32

#: Bytes the integrator moves per particle and step (Heun: the predictor
#: reads position, velocity, angular velocity, force, torque, mass and
#: inertia and writes the predicted three; the corrector reads those, the
#: predicted ones, both force totals and the build position and writes three);
#: a spheroid adds its quaternion, axis and body-frame rates (about 400).
INTEGRATION_BYTES_SPHERES = (5 * 24 + 16 + 3 * 24) + (9 * 24 + 8 + 3 * 24)
INTEGRATION_BYTES_SPHEROIDS = INTEGRATION_BYTES_SPHERES + 400


def integration_operations(spheroid, heun):
    """Floating-point operations per particle of the integrator's block
    kernels for this variant (after a step has compiled or loaded them): a
    fresh copy of each is compiled for the signature the step uses (the
    cached kernels carry no inspectable IR), and its loop body over the
    particles counted. ``None`` where LLVM vectorised that loop (a static
    count would then add the vector body and the scalar remainder)."""
    kernels = ((heun_predict, heun_correct) if heun else
               (verlet_first_half, verlet_second_half))
    total = {"flops": 0, "divisions": 0, "square_roots": 0}
    for function in kernels:
        signatures = [s for s in function.signatures
                      if getattr(s[-1], "literal_value", None) is spheroid]
        if not signatures:
            return None
        fresh = kernel(function.py_func, noinline=True, cache=False, error_model="numpy")
        fresh.compile(signatures[0])
        llvm = fresh.inspect_llvm(signatures[0])
        if "isvectorized" in llvm:
            return None
        for key, value in fp_operations(llvm).items():
            total[key] += value
    return total


def estimate_limit(result, counts, integration, clock, spheroid):
    """The least time a particle-step can take on this CPU for the work the
    breakdown counted (``result`` of ``measure``, ``counts`` of
    ``operation_counts``, ``integration`` of ``integration_operations``,
    ``clock`` in Hz): the operations per particle-step from the measured
    counts of pairs, solves, Newton iterations and contacts, against the
    peak of scalar code (two FMAs a cycle, the divider) and of 256-bit
    vectors, and the bytes against the L2 cache. ``F''`` is counted at
    every Newton iteration that computes ``F'`` (an upper bound: an
    iteration that reuses the last ``F''`` skips it)."""
    n_eval = result["evaluations_per_step"]
    listed = result["listed_pairs_per_particle"]
    per_pair = {"flops": 0.0, "divisions": 0.0, "square_roots": 0.0}

    def add(piece, times):
        for key in per_pair:
            per_pair[key] += times * piece[key]

    contacts = result["contacts_per_listed_pair"]
    near = result["near_per_listed_pair"]
    if spheroid:
        add(counts["separation_spheroids"], 1.0)
        solves = result["solves_per_listed_pair"]
        apart, touching = (np.array(result["newton_histogram"][key])
                           for key in ("apart", "contact"))
        total = max(1, apart.sum() + touching.sum())
        values = (np.arange(apart.shape[0]) * (apart + touching)).sum() / total * solves
        slopes = values - apart.sum() / total * solves
        add(counts["value"], values)
        add(counts["slope"], slopes)
        add(counts["curvature"], slopes)
        per_pair["flops"] += (solves * SOLVE_SETUP_FLOPS + slopes * NEWTON_STEP_FLOPS
                              + contacts * CONTACT_RESULT_FLOPS)
        per_pair["divisions"] += slopes + contacts
        per_pair["square_roots"] += contacts
    else:
        add(counts["separation_spheres"], 1.0)
        add(counts["sphere_contact"], near)
    add(counts["force"], contacts)
    per_pair["flops"] += contacts * ACCUMULATION_FLOPS
    work = {key: n_eval * listed * value for key, value in per_pair.items()}
    if integration is not None:
        for key in work:
            work[key] += integration[key]
    pair_bytes = PAIR_BYTES_SPHEROIDS if spheroid else PAIR_BYTES_SPHERES
    data = (n_eval * listed * (pair_bytes + contacts * CONTACT_BYTES)
            + (INTEGRATION_BYTES_SPHEROIDS if spheroid else INTEGRATION_BYTES_SPHERES))
    cycle_ns = 1e9 / clock
    scalar = max(work["flops"] / SCALAR_FLOPS_PER_CYCLE,
                 work["divisions"] * DIVISION_CYCLES
                 + work["square_roots"] * SQUARE_ROOT_CYCLES) * cycle_ns
    vector = max(work["flops"] / VECTOR_FLOPS_PER_CYCLE,
                 (work["divisions"] * DIVISION_CYCLES
                  + work["square_roots"] * SQUARE_ROOT_CYCLES) / 4) * cycle_ns
    memory = data / L2_BYTES_PER_CYCLE * cycle_ns
    measured = result["ns_per_particle_step"]["step"]
    return {
        "flops_per_particle_step": work["flops"],
        "divisions_per_particle_step": work["divisions"],
        "square_roots_per_particle_step": work["square_roots"],
        "integration_flops_per_particle": None if integration is None
        else integration["flops"],
        "bytes_per_particle_step": data,
        "clock_ghz": clock / 1e9,
        "scalar_limit_ns": scalar,
        "vector_limit_ns": vector,
        "l2_limit_ns": memory,
        "measured_ns": measured,
        "measured_over_scalar_limit": measured / scalar,
        "measured_over_vector_limit": measured / vector,
        "achieved_gflops": work["flops"] / measured,
    }
