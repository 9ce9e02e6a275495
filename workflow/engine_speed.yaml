# Measured engine speed: particle-steps per CPU second, one thread.
# Used by the run-time estimates (workflow/rules/common.smk) and by
# `snakemake estimate`. Regenerate (README, 'Cost before running'):
#   python -m analysis engine-speed BENCH.jsonl --command ... --machine ... --out THIS
command: for i in heun verlet; do NUMBA_NUM_THREADS=1 python -m engine bench --alpha 1.0 --alpha 1.02
  --alpha 2.0 --N 1024 --phi 0.652 --gammadot 1e-4 --integrator $i --threads 1 --seconds 3; done > BENCH.jsonl
machine: Intel Xeon (2 cores, shared with other jobs), 1 thread, numba 0.68.1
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
  particle_steps_per_second: 3893000.0
- alpha: 1.0
  integrator: verlet
  particle_steps_per_second: 6991000.0
- alpha: 1.02
  integrator: heun
  particle_steps_per_second: 1222000.0
- alpha: 1.02
  integrator: verlet
  particle_steps_per_second: 1969000.0
- alpha: 2.0
  integrator: heun
  particle_steps_per_second: 456600.0
- alpha: 2.0
  integrator: verlet
  particle_steps_per_second: 797300.0
