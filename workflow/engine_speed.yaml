# Measured engine speed: particle-steps per CPU second, one thread.
# Used by the run-time estimates (workflow/rules/cluster.smk) and by
# `snakemake estimate`. Regenerate (docs/performance.md):
#   python -m analysis engine-speed BENCH.jsonl --command ... --machine ... --out THIS
command: 'python -m analysis engine-speed /work/notes/s13/bench.jsonl --sizes /work/notes/s13/sizes.jsonl
  --out workflow/engine_speed.yaml --command for i in heun verlet; do NUMBA_NUM_THREADS=1 python -m engine
  bench --alpha 1.0 --alpha 1.02 --alpha 2.0 --N 1024 --phi 0.652 --gammadot 1e-4 --integrator $i --threads
  1 --seconds 3; done > BENCH.jsonl (steady state: warm-up strain 0.5) --size-command for N in 1024 8192
  65536; do NUMBA_NUM_THREADS=1 python -m engine bench --N $N --alpha 1.0 --alpha 1.02 --phi 0.652 --gammadot
  1e-4 --warmup-strain 0.01 --threads 1 --seconds 3; done > SIZES.jsonl (alpha = 2.0 not measured: below
  its jamming density at large N) --machine ... (1 more arguments)'
machine: AMD EPYC Zen 5 (family 26 model 2; 2 vCPUs, KVM, L2 1 MiB per core), 1 thread, numba 0.68.1,
  2026-12-25 (thirteenth session)
context:
  phi: 0.652
  gammadot: 0.0001
  dt: 0.1
  threads: 1
  numba_version: 0.68.1
  warmup_strain: 0.5
size_command: 'for N in 1024 8192 65536; do NUMBA_NUM_THREADS=1 python -m engine bench --N $N --alpha
  1.0 --alpha 1.02 --phi 0.652 --gammadot 1e-4 --warmup-strain 0.01 --threads 1 --seconds 3; done > SIZES.jsonl
  (alpha = 2.0 not measured: below its jamming density at large N)'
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
  particle_steps_per_second: 10930000.0
- alpha: 1.0
  integrator: verlet
  N: 1024
  particle_steps_per_second: 18940000.0
- alpha: 1.02
  integrator: heun
  N: 1024
  particle_steps_per_second: 3875000.0
- alpha: 1.02
  integrator: verlet
  N: 1024
  particle_steps_per_second: 6126000.0
- alpha: 2.0
  integrator: heun
  N: 1024
  particle_steps_per_second: 2117000.0
- alpha: 2.0
  integrator: verlet
  N: 1024
  particle_steps_per_second: 3412000.0
- alpha: 1.0
  integrator: heun
  N: 8192
  particle_steps_per_second: 9919000.0
  size_bench_speed: 9969000.0
  size_ratio: 0.9078
- alpha: 1.0
  integrator: heun
  N: 65536
  particle_steps_per_second: 6851000.0
  size_bench_speed: 6885000.0
  size_ratio: 0.627
- alpha: 1.02
  integrator: heun
  N: 8192
  particle_steps_per_second: 4184000.0
  size_bench_speed: 4188000.0
  size_ratio: 1.08
- alpha: 1.02
  integrator: heun
  N: 65536
  particle_steps_per_second: 2588000.0
  size_bench_speed: 2590000.0
  size_ratio: 0.6677
thread_command: 'python -m analysis thread-speedup /work/notes/s25/threads.jsonl --speed-file workflow/engine_speed.yaml
  --machine AMD EPYC Zen 5 (family 26; 2 vCPUs, KVM; 2-thread speed varies with the host''s phases, and
  the two vCPUs shared one core''s vector units in part of the runs: docs/performance.md), numba 0.68.1,
  threading layer omp, team step, crossing runs dealt, sphere crossing pairs computed in both blocks;
  six rounds of 1 then 2 threads, mean of each --command for r in 1 2 3 4 5 6; do for t in 1 2; do NUMBA_NUM_THREADS=$t
  python -m engine bench --alpha 1.0 --alpha 1.02 --alpha 2.0 --N 1024 --phi 0.652 --gammadot 1e-4 --threads
  $t --warmup-strain 0.05 --seconds 3; done; done > BENCH.jsonl'
thread_machine: 'AMD EPYC Zen 5 (family 26; 2 vCPUs, KVM; 2-thread speed varies with the host''s phases,
  and the two vCPUs shared one core''s vector units in part of the runs: docs/performance.md), numba 0.68.1,
  threading layer omp, team step, crossing runs dealt, sphere crossing pairs computed in both blocks;
  six rounds of 1 then 2 threads, mean of each'
thread_speedups:
- alpha: 1.0
  integrator: heun
  N: 1024
  threads: 2
  speedup: 1.51
- alpha: 1.02
  integrator: heun
  N: 1024
  threads: 2
  speedup: 1.53
- alpha: 2.0
  integrator: heun
  N: 1024
  threads: 2
  speedup: 1.45
