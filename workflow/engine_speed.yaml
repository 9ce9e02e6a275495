# Measured engine speed: particle-steps per CPU second, one thread.
# Used by the run-time estimates (workflow/rules/cluster.smk) and by
# `snakemake estimate`. Regenerate (docs/performance.md):
#   python -m analysis engine-speed BENCH.jsonl --command ... --machine ... --out THIS
command: 'for i in heun verlet; do NUMBA_NUM_THREADS=1 python -m engine bench --alpha 1.0 --alpha 1.02
  --alpha 2.0 --N 1024 --phi 0.652 --gammadot 1e-4 --integrator $i --threads 1 --seconds 3; done > BENCH.jsonl
  (steady state: warm-up strain 0.5)'
machine: Intel Xeon (2 cores, KVM), 1 thread, numba 0.68.1, issue-8 work round 3 (FMA, centre-line plane,
  screening), steady-state bench
context:
  N: 1024
  phi: 0.652
  gammadot: 0.0001
  dt: 0.1
  threads: 1
  numba_version: 0.68.1
speeds:
- alpha: 1.0
  integrator: heun
  particle_steps_per_second: 6085000.0
- alpha: 1.0
  integrator: verlet
  particle_steps_per_second: 10760000.0
- alpha: 1.02
  integrator: heun
  particle_steps_per_second: 1592000.0
- alpha: 1.02
  integrator: verlet
  particle_steps_per_second: 2662000.0
- alpha: 2.0
  integrator: heun
  particle_steps_per_second: 935200.0
- alpha: 2.0
  integrator: verlet
  particle_steps_per_second: 1731000.0
