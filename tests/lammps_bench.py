"""Benchmark (not a test): the engine's one-thread speed beside LAMMPS's
``gran/hooke`` spheres on the same ``N``, ``phi`` and shear, in one process
and one run, so that the ratio is a property of the codes, not of the
machine's mood (issue #28; docs/performance.md, "Beside LAMMPS").

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 LD_LIBRARY_PATH=DIR \\
        .venv/bin/python tests/lammps_bench.py --alpha 1.0 --alpha 1.02 --alpha 2.0

LAMMPS is not a dependency of the project: ``pip install lammps`` into the
environment that runs this, and Debian's ``libmpich12`` with
``libmpich.so.12`` linked as ``libmpi.so.12`` in ``DIR``.

The LAMMPS side: ``atom_style sphere``, bidisperse diameters 1 and 1.4 (the
engine's, mass ``d^3``), ``pair_style gran/hooke 1.0 0.0 1.0 0.0 0.0 0``
(normal spring 1, normal damping 1, no tangential force), timestep 0.1,
``fix nve/sphere``, Lees–Edwards shear by ``fix deform`` of the ``xy`` tilt
with ``remap v``, skin 0.2, one process. It starts from the engine's sphere
state after ``--warmup-strain`` (the same particles, positions and
velocities) and is sheared a further ``--lammps-warmup`` steps before it is
timed. Each engine scene is ``engine.bench.bench_scene`` (its own warm-up,
one thread). The codes take turns for ``--rounds`` rounds; one JSON line per
timing, then one per scene with the medians and the ratio to LAMMPS (the
median of the rounds' ratios, each the engine beside the LAMMPS run of its
round).
"""
import argparse
import json
import os
import statistics
import tempfile
import time

import numpy as np

from engine import Scene, System
from engine.bench import bench_scene


def write_lammps_data(path, system):
    """The sphere state of ``system`` as a LAMMPS data file (``atom_style
    sphere``, triclinic box whose ``xy`` tilt is the Lees–Edwards offset)."""
    # Python floats: their repr is the shortest exact decimal, which LAMMPS reads.
    length = float(system.box_length)
    tilt = (float(system.offset) + 0.5 * length) % length - 0.5 * length
    diameter = system.particles.diameter.tolist()
    density = (system.particles.mass / (np.pi / 6.0 * system.particles.diameter ** 3)
               ).tolist()
    lines = ["LAMMPS data file of an engine state", "",
             f"{system.scene.N} atoms", "1 atom types",
             f"0.0 {length!r} xlo xhi", f"0.0 {length!r} ylo yhi",
             f"0.0 {length!r} zlo zhi", f"{tilt!r} 0.0 0.0 xy xz yz", "",
             "Atoms # sphere", ""]
    for k, (x, y, z) in enumerate(system.pos.tolist()):
        lines.append(f"{k + 1} 1 {diameter[k]!r} {density[k]!r} {x!r} {y!r} {z!r}")
    lines += ["", "Velocities", ""]
    for k, ((vx, vy, vz), (wx, wy, wz)) in enumerate(zip(system.vel.tolist(),
                                                          system.omega.tolist())):
        lines.append(f"{k + 1} {vx!r} {vy!r} {vz!r} {wx!r} {wy!r} {wz!r}")
    with open(path, "w") as handle:
        handle.write("\n".join(lines) + "\n")


def lammps_speed(data_path, gammadot, warmup_steps, seconds):
    """Particle-steps per second of LAMMPS from ``data_path``, timed over
    runs of 500 steps for at least ``seconds`` after ``warmup_steps``."""
    from lammps import lammps  # not a dependency: see the module docstring
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    for command in ["units lj", "atom_style sphere", "dimension 3", "boundary p p p",
                    "newton off", "comm_modify vel yes", f"read_data {data_path}",
                    "pair_style gran/hooke 1.0 0.0 1.0 0.0 0.0 0", "pair_coeff * *",
                    "neighbor 0.2 bin", "neigh_modify delay 0 every 1 check yes",
                    "timestep 0.1", "fix integrate all nve/sphere",
                    f"fix shear all deform 1 xy erate {gammadot!r} remap v",
                    "thermo 0", f"run {warmup_steps}"]:
        lmp.command(command)
    atoms = lmp.get_natoms()
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        lmp.command("run 500 pre no post no")
        steps += 500
    elapsed = time.perf_counter() - start
    lmp.close()
    return atoms * steps / elapsed


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--alpha", type=float, action="append")
    parser.add_argument("--N", type=int, default=1024)
    parser.add_argument("--phi", type=float, default=0.65)
    parser.add_argument("--gammadot", type=float, default=1e-4)
    parser.add_argument("--warmup-strain", type=float, default=0.05)
    parser.add_argument("--lammps-warmup", type=int, default=2000)
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    alphas = args.alpha or [1.0, 1.02, 2.0]
    if os.environ.get("OMP_NUM_THREADS") != "1" or \
            os.environ.get("NUMBA_NUM_THREADS") != "1":
        parser.error("run with OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1: one thread each")
    spheres = System.create(Scene(N=args.N, alpha=1.0, phi=args.phi,
                                  gammadot=args.gammadot))
    spheres.advance_strain(args.warmup_strain)
    speeds = {"lammps": []}
    with tempfile.TemporaryDirectory() as folder:
        data_path = os.path.join(folder, "spheres.data")
        write_lammps_data(data_path, spheres)
        for round_ in range(args.rounds):
            speed = lammps_speed(data_path, args.gammadot, args.lammps_warmup,
                                 args.seconds)
            speeds["lammps"].append(speed)
            print(json.dumps({"code": "lammps gran/hooke", "round": round_,
                              "particle_steps_per_second": speed}), flush=True)
            for alpha in alphas:
                scene = Scene(N=args.N, alpha=alpha, phi=args.phi, gammadot=args.gammadot)
                row = bench_scene(scene, min_seconds=args.seconds, threads=1,
                                  warmup_strain=args.warmup_strain)
                speeds.setdefault(alpha, []).append(row["particle_steps_per_second"])
                print(json.dumps({"code": "engine", "alpha": alpha, "round": round_,
                                  "particle_steps_per_second":
                                      row["particle_steps_per_second"],
                                  "contacts_per_particle": row["contacts_per_particle"]}),
                      flush=True)
    # A shared machine's speed drifts between rounds: the ratio of a round
    # (the engine beside the LAMMPS run just before it) is the measurement.
    reference = statistics.median(speeds["lammps"])
    for alpha in alphas:
        ratios = [e / l for e, l in zip(speeds[alpha], speeds["lammps"])]
        print(json.dumps({"summary": True, "alpha": alpha, "N": args.N, "phi": args.phi,
                          "gammadot": args.gammadot,
                          "engine_median": statistics.median(speeds[alpha]),
                          "lammps_median": reference,
                          "engine_over_lammps_by_round": ratios,
                          "engine_over_lammps": statistics.median(ratios)}), flush=True)


if __name__ == "__main__":
    main()
