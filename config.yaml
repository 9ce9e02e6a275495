# Configuration of the pipeline. Choose a scale with `--config scale=NAME`.
# Validated against workflow/schemas/config.schema.yaml at start.
#
# Every run is one scene (alpha, phi, gammadot, mu, N) with the scale's
# integrator settings; docs/figures.md says which runs each figure needs, and
# workflow/rules/figure_runs.smk turns that into paths.

scale: quick

# Measured engine speed (particle-steps per CPU second) behind every run-time
# estimate: `snakemake estimate` and the cluster runtimes. docs/performance.md, "Re-measuring
# the speed file", says how to re-measure it.
engine_speed: workflow/engine_speed.yaml

# Measured one-run errors per strain (python -m analysis error-per-strain):
# the strains a scale's accuracy targets are expected to need, for the
# estimate and the cluster runtimes (docs/stopping.md, "In the workflow").
error_per_strain: workflow/error_per_strain.yaml

# The longest runtime (minutes) a cluster job may ask for: set it to your
# partition's time limit. A run expected to take longer is split into segments,
# one job each, that continue from one another (docs/cluster.md).
slurm_max_runtime: 2880

scales:
  # The whole DAG with tiny runs, for the test suite (a few minutes on 2 cores).
  smoke:
    N: 128
    N_large: 256
    dt: 0.1
    integrator: heun
    # 1e-8: within the statistical error in both cost studies, 15 % cheaper
    # than 1e-10 (docs/cost-study.md).
    contact_tolerance: 1.0e-8
    seed: 1
    warmup_strain: 0.02
    production_strain: 0.04
    sample_interval: 0.004
    gammadots: [1.0e-2, 2.0e-2, 5.0e-2, 1.0e-1]
    alphas: [1.0, 1.02, 1.5]
    alphas_wz: [1.02, 1.5]
    phis: [0.62, 0.648, 0.652]
    phi_scan: [0.62, 0.64, 0.66, 0.68]
    # Smoke runs are far too short for a steady state, so phi_J(1.5) cannot be
    # determined from them: it is configured (the quick scale determines it).
    phi_J: {"1.0": 0.648, "1.02": 0.652, "1.5": 0.66}
    mu_capped: 0.1
    chain_init: true
    # The cost-accuracy study (`snakemake cost`), tiny: seconds, for the tests.
    cost:
      alpha: 1.02
      gammadot: 5.0e-2
      warmup_strain: 0.02
      sample_interval: 0.004
      reference: {dt: 0.05, integrator: heun, contact_tolerance: 1.0e-12, strain: 0.16,
                  N: 128}
      vary:
        dt: [0.05, 0.1, 0.2, 0.4]
        contact_tolerance: [1.0e-4, 1.0e-6, 1.0e-8, 1.0e-10]
        strain: [0.02, 0.04, 0.08, 0.16]
        N: [64, 128, 256]

  # The default: every figure from real data at reduced N, on a shear-rate
  # ladder from the study's top rate 1e-4 up to 1e-2 (docs/scales.md says
  # what it can and cannot show). About 25 minutes on 2 cores.
  quick:
    N: 256
    N_large: 512
    dt: 0.1
    # Heun at dt = 0.1 and tolerance 1e-8: within the statistical error in
    # both replica cost studies (docs/cost-study.md, "Current verdicts"); 1e-8
    # is 15 % cheaper than 1e-10.
    integrator: heun
    contact_tolerance: 1.0e-8
    seed: 1
    warmup_strain: 0.5
    warmup_strain_chained: 0.2
    production_strain: 1.0
    sample_interval: 0.01
    # The ladder at phi_J(alpha) (fits to gammadot -> 0): two decades, 1-2-5.
    gammadots: [1.0e-4, 2.0e-4, 5.0e-4, 1.0e-3, 2.0e-3, 5.0e-3, 1.0e-2]
    # The density sweeps (panels against phi): one rate a decade.
    sweep_gammadots: [1.0e-4, 1.0e-3, 1.0e-2]
    # The phi_J scans: the top of the ladder (phi_J is found where p(gammadot)
    # behaves as for spheres at their phi_J over the same rates).
    scan_gammadots: [1.0e-3, 2.0e-3, 5.0e-3, 1.0e-2]
    alphas: [1.0, 1.02, 1.5, 2.0]
    alphas_wz: [1.02, 1.5, 2.0]
    phis: [0.50, 0.54, 0.58, 0.60, 0.62, 0.64, 0.648, 0.652, 0.66]
    phi_scan: [0.62, 0.64, 0.66, 0.68, 0.70, 0.72, 0.74]
    phi_J: {"1.0": 0.648, "1.02": 0.652}
    mu_capped: 0.1
    chain_init: true
    # The error check (`snakemake error_check`, docs/errors.md): 12 seeds of
    # scenes dense (at phi_J) and dilute, spheres and spheroids, at two rates;
    # the spread of the 12 means against each run's reported error. Replica 0
    # is the scale's own run; at 1e-3 each replica runs its own chain from
    # 1e-2. 144 runs, about 40 CPU minutes (most of it starting the runs).
    error_check:
      replicas: 12
      scenes:
        - {alpha: 1.0, phi: 0.648, gammadot: 1.0e-2}
        - {alpha: 1.0, phi: 0.648, gammadot: 1.0e-3}
        - {alpha: 1.02, phi: 0.652, gammadot: 1.0e-2}
        - {alpha: 1.02, phi: 0.652, gammadot: 1.0e-3}
        - {alpha: 1.0, phi: 0.54, gammadot: 1.0e-2}
        - {alpha: 1.02, phi: 0.54, gammadot: 1.0e-2}
        - {alpha: 1.02, phi: 0.54, gammadot: 1.0e-3}
        - {alpha: 2.0, phi: 0.70, gammadot: 1.0e-2}
    # The cost-accuracy study (`snakemake cost`): about ten CPU minutes.
    # 4 replicas of strain 8 (in standard strains 1): the deviation's error is
    # sqrt(2 / 32) = 0.25 sigma_std, so a systematic error of 0.5 sigma_std
    # is resolved at two errors (docs/cost-study.md).
    cost:
      alpha: 1.02
      gammadot: 1.0e-2
      warmup_strain: 0.5
      sample_interval: 0.01
      replicas: 4
      reference: {dt: 0.0125, integrator: heun, contact_tolerance: 1.0e-12, strain: 8.0,
                  N: 256}
      vary:
        dt: [0.025, 0.05, 0.1, 0.2, 0.3]
        contact_tolerance: [1.0e-4, 1.0e-6, 1.0e-8, 1.0e-10]
        strain: [0.25, 0.5, 1.0, 2.0]
        N: [128, 256, 512]

  # Between quick and paper: the study's N = 1024 and its top two decades of
  # shear rate, 1e-6 to 1e-4, for every figure, and the aspect ratios the
  # trends in alpha need. Overnight on a 32-core machine
  # (`snakemake --cores 32 --config scale=workstation`; `snakemake estimate
  # --config scale=workstation` prints its CPU hours).
  workstation:
    N: 1024
    # fig 11c at N = 1024 too: larger runs at 1e-6 would take longer than
    # the 6 hours a run may take here.
    N_large: 1024
    dt: 0.1
    integrator: heun
    contact_tolerance: 1.0e-10
    seed: 1
    warmup_strain: 0.5
    warmup_strain_chained: 0.2
    production_strain: 1.0
    sample_interval: 0.01
    gammadots: [1.0e-6, 2.0e-6, 5.0e-6, 1.0e-5, 2.0e-5, 5.0e-5, 1.0e-4]
    scan_gammadots: [1.0e-5, 2.0e-5, 5.0e-5, 1.0e-4]
    alphas: [1.0, 1.02, 1.05, 1.1, 1.2, 1.3, 1.4, 1.5, 1.75, 2.0, 2.5]
    alphas_wz: [1.02, 1.1, 1.5, 2.0, 2.5]
    phis: [0.50, 0.54, 0.58, 0.60, 0.62, 0.64, 0.648, 0.652, 0.66]
    phi_scan: [0.64, 0.65, 0.66, 0.67, 0.68, 0.69, 0.70, 0.71, 0.72]
    phi_J: {"1.0": 0.648}
    mu_capped: 0.1
    chain_init: true
    # The cost-accuracy study at the study's N and top rate (as at the paper scale).
    cost:
      alpha: 1.02
      phi: 0.652                 # the study's phi_J(1.02); here phi_J(1.02) is determined
      gammadot: 1.0e-4
      warmup_strain: 0.5
      sample_interval: 0.01
      reference: {dt: 0.0125, integrator: heun, contact_tolerance: 1.0e-12, strain: 8.0,
                  N: 1024}
      vary:
        dt: [0.025, 0.05, 0.1, 0.2, 0.3]
        contact_tolerance: [1.0e-4, 1.0e-6, 1.0e-8, 1.0e-10]
        strain: [0.25, 0.5, 1.0, 2.0]
        N: [256, 1024, 4096]

  # The full study (docs/figures.md), for a cluster.
  paper:
    N: 1024
    # Fig 11c from replicas of N = 1024 (wz below), not the study's N = 65536
    # runs: the replicas check measured the same -wz/gammadot both ways
    # (docs/replicas.md, "The paper scale's fig 11c"), and N = 65536 would
    # put a critical path of years on the scale. The study's own choice is
    # one override away (the same section).
    N_large: 1024
    dt: 0.1
    integrator: heun
    contact_tolerance: 1.0e-10
    seed: 1
    warmup_strain: 0.5
    production_strain: 1.0
    sample_interval: 0.01
    gammadots: [1.0e-8, 2.0e-8, 5.0e-8, 1.0e-7, 2.0e-7, 5.0e-7, 1.0e-6, 2.0e-6, 5.0e-6,
                1.0e-5, 2.0e-5, 5.0e-5, 1.0e-4]
    alphas: [1.0, 1.02, 1.05, 1.1, 1.2, 1.3, 1.4, 1.5, 1.75, 2.0, 2.25, 2.5]
    alphas_wz: [1.02, 1.1, 1.5, 2.0, 2.5]
    phis: [0.50, 0.54, 0.58, 0.60, 0.62, 0.63, 0.64, 0.645, 0.648, 0.652, 0.655, 0.66,
           0.67, 0.68]
    phi_scan: [0.64, 0.65, 0.66, 0.67, 0.68, 0.69, 0.70, 0.71, 0.72]
    # phi_J(alpha) from scans reaching two decades into the study's range
    # (the comparison's gate for phi_J, A5), not down to 1e-8: a ladder at a
    # determined phi_J waits for its scan, and scans to 1e-8 would double the
    # critical path (docs/replicas.md, "A paper scale that can finish").
    scan_gammadots: [1.0e-6, 2.0e-6, 5.0e-6, 1.0e-5, 2.0e-5, 5.0e-5, 1.0e-4]
    phi_J: {"1.0": 0.648, "1.02": 0.652}
    mu_capped: 0.1
    chain_init: true
    # Every scene as 4 replicas that share its production (each runs strain
    # 0.25 after its own warm-up), so that a chain to 1e-8 takes 0.75 of
    # strain a rate instead of 1.5; its error is that of one strain-1 run.
    # Fig 11c's scenes (alphas_wz at phi_J) take 19 more replicas of the same
    # kind: 23 x 0.25 = 5.75 of production, an error on -wz/gammadot of
    # 0.006 by the error per strain of error_per_strain.yaml raised by the
    # 1.5 the recomputed errors add to it (docs/replicas.md).
    ensemble_production: true
    replicas: {ladder: 4, sweeps: 4, scans: 4, wz: 23}
    # Runs expected to take over 40 hours on one thread ask for two threads
    # where the speed file's measured speed-up says they pay: the critical
    # path's lowest rates (docs/replicas.md, "A paper scale that can finish").
    threads: {most: 2, from_hours: 40}
    # The cost-accuracy study (`snakemake cost`) of the issue: N = 1024 at phi_J(1.02).
    cost:
      alpha: 1.02
      gammadot: 1.0e-4
      warmup_strain: 0.5
      sample_interval: 0.01
      reference: {dt: 0.0125, integrator: heun, contact_tolerance: 1.0e-12, strain: 8.0,
                  N: 1024}
      vary:
        dt: [0.025, 0.05, 0.1, 0.2, 0.3]
        contact_tolerance: [1.0e-4, 1.0e-6, 1.0e-8, 1.0e-10]
        strain: [0.25, 0.5, 1.0, 2.0]
        N: [256, 1024, 4096]

  # The replicas check (docs/replicas.md): fig 11c's scenes (alpha 1.02 and
  # 1.5 at 1e-3 and 1e-4) once at N = 8192 and as 8 independent replicas of
  # N = 1024, side by side: `snakemake --cores 2 replicas_check --config
  # scale=check` (about 70 CPU minutes). Only that target is meant for this
  # scale.
  check:
    N: 1024
    N_large: 8192
    dt: 0.1
    integrator: heun
    contact_tolerance: 1.0e-8
    seed: 1
    warmup_strain: 0.5
    warmup_strain_chained: 0.2
    production_strain: 0.5
    sample_interval: 0.005
    gammadots: [1.0e-4, 1.0e-3]
    alphas: [1.0, 1.02]
    alphas_wz: [1.02, 1.5]
    phis: [0.652]
    phi_scan: [0.70]
    # phi_J(1.5) is not configured at any other scale (the quick scale
    # determines it); 0.70 is near it. The check compares two ways of
    # averaging the same scene, for which the exact phi_J does not matter.
    phi_J: {"1.0": 0.648, "1.02": 0.652, "1.5": 0.70}
    mu_capped: 0.1
    chain_init: true
    replicas_check: {replicas: 8}
    # Not meant to be run at this scale; the schema asks every scale for one.
    cost:
      alpha: 1.02
      gammadot: 1.0e-3
      warmup_strain: 0.5
      sample_interval: 0.005
      reference: {dt: 0.05, integrator: heun, contact_tolerance: 1.0e-12, strain: 0.5,
                  N: 1024}
      vary:
        dt: [0.025, 0.05, 0.1, 0.2]
        contact_tolerance: [1.0e-4, 1.0e-6, 1.0e-8, 1.0e-10]
        strain: [0.125, 0.25, 0.5, 1.0]
        N: [256, 512, 1024]
