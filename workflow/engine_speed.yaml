# Measured engine speed: particle-steps per CPU second, one thread.
# Used by the run-time estimates (workflow/rules/cluster.smk) and by
# `snakemake estimate`. Regenerate (docs/performance.md):
#   python -m analysis engine-speed BENCH.jsonl --command ... --machine ... --out THIS
command: 'python -m analysis engine-speed /work/notes/s20/steady.jsonl --sizes /work/notes/s20/sizes.jsonl
  --command for i in heun verlet; do NUMBA_NUM_THREADS=1 python -m engine bench --alpha 1.0 --alpha 1.02
  --alpha 2.0 --N 1024 --phi 0.652 --gammadot 1e-4 --integrator $i --threads 1 --seconds 3; done > BENCH.jsonl
  (steady state: warm-up strain 0.5) --size-command for N in 1024 8192 65536; do NUMBA_NUM_THREADS=1 python
  -m engine bench --N $N --alpha 1.0 --alpha 1.02 --phi 0.652 --gammadot 1e-4 --warmup-strain 0.01 --threads
  1 --seconds 3; done > SIZES.jsonl (N = 65536 spheres measured twice, 3.15e6 and 3.72e6; alpha 2.0 left
  out: after this warm-up its contacts per particle are 3.5 at N = 1024 and 0.5 at 8192 and 65536, so
  its speed ratio is not one of size) --machine Intel Xeon (2 cores, KVM, L2 2 MiB per core), 1 thread,
  numba 0.68.1, records engine (9337dcb) --out ... (1 more arguments)'
machine: Intel Xeon (2 cores, KVM, L2 2 MiB per core), 1 thread, numba 0.68.1, records engine (9337dcb)
context:
  phi: 0.652
  gammadot: 0.0001
  dt: 0.1
  threads: 1
  numba_version: 0.68.1
  warmup_strain: 0.5
size_command: 'for N in 1024 8192 65536; do NUMBA_NUM_THREADS=1 python -m engine bench --N $N --alpha
  1.0 --alpha 1.02 --phi 0.652 --gammadot 1e-4 --warmup-strain 0.01 --threads 1 --seconds 3; done > SIZES.jsonl
  (N = 65536 spheres measured twice, 3.15e6 and 3.72e6; alpha 2.0 left out: after this warm-up its contacts
  per particle are 3.5 at N = 1024 and 0.5 at 8192 and 65536, so its speed ratio is not one of size)'
size_context:
  phi: 0.652
  gammadot: 0.0001
  dt: 0.1
  threads: 1
  numba_version: 0.68.1
  warmup_strain: 0.010000000000000002
speeds:
- alpha: 1.0
  integrator: heun
  N: 1024
  particle_steps_per_second: 6024000.0
- alpha: 1.0
  integrator: verlet
  N: 1024
  particle_steps_per_second: 11430000.0
- alpha: 1.02
  integrator: heun
  N: 1024
  particle_steps_per_second: 1588000.0
- alpha: 1.02
  integrator: verlet
  N: 1024
  particle_steps_per_second: 2610000.0
- alpha: 2.0
  integrator: heun
  N: 1024
  particle_steps_per_second: 955200.0
- alpha: 2.0
  integrator: verlet
  N: 1024
  particle_steps_per_second: 1753000.0
- alpha: 1.0
  integrator: heun
  N: 8192
  particle_steps_per_second: 3748000.0
  size_bench_speed: 3997000.0
  size_ratio: 0.6221
- alpha: 1.0
  integrator: heun
  N: 65536
  particle_steps_per_second: 3223000.0
  size_bench_speed: 3438000.0
  size_ratio: 0.5351
- alpha: 1.02
  integrator: heun
  N: 8192
  particle_steps_per_second: 1387000.0
  size_bench_speed: 1574000.0
  size_ratio: 0.8736
- alpha: 1.02
  integrator: heun
  N: 65536
  particle_steps_per_second: 1227000.0
  size_bench_speed: 1392000.0
  size_ratio: 0.7727
thread_command: 'python -m analysis thread-speedup /work/notes/threads/bench.jsonl --speed-file workflow/engine_speed.yaml
  --machine AMD EPYC (2 vCPUs, KVM; 2-thread speed varies with the host''s phases, up to 1.7x between
  runs: docs/performance.md), numba 0.68.1, threading layer omp; three rounds alternating 1 and 2 threads,
  mean of each --command for r in 1 2 3; do for t in 1 2; do NUMBA_NUM_THREADS=2 python -m engine bench
  --alpha 1.0 --alpha 1.02 --alpha 2.0 --N 1024 --phi 0.652 --gammadot 1e-4 --threads $t --warmup-strain
  0.05 --seconds 3; done; done > BENCH.jsonl'
thread_machine: 'AMD EPYC (2 vCPUs, KVM; 2-thread speed varies with the host''s phases, up to 1.7x between
  runs: docs/performance.md), numba 0.68.1, threading layer omp; three rounds alternating 1 and 2 threads,
  mean of each'
thread_speedups:
- alpha: 1.0
  integrator: heun
  N: 1024
  threads: 2
  speedup: 1.04
- alpha: 1.02
  integrator: heun
  N: 1024
  threads: 2
  speedup: 1.25
- alpha: 2.0
  integrator: heun
  N: 1024
  threads: 2
  speedup: 1.33
