$schema: "https://json-schema.org/draft/2020-12/schema"
description: Configuration of the shear-jamming pipeline (config.yaml).
type: object
additionalProperties: false
required: [scale, scales]
properties:
  scale:
    type: string
    description: which entry of `scales` to build (smoke, quick, paper, or your own)
  engine_speed:
    type: string
    default: workflow/engine_speed.yaml
    description: measured engine speeds (python -m analysis engine-speed), relative to
      the Snakefile's folder unless absolute
  error_per_strain:
    type: string
    default: workflow/error_per_strain.yaml
    description: measured one-run errors per strain (python -m analysis error-per-strain),
      behind the strains that accuracy targets are expected to need; relative to the
      Snakefile's folder unless absolute
  wall_limit:
    enum: [auto, true, false, "true", "false"]
    default: auto
    description: pass each run's time limit less 5 minutes as --max-wall-time, so that
      it stops cleanly with a checkpoint (exit 75) for the retry; auto = when a cluster
      executor runs the jobs (docs/cluster.md)
  slurm_max_runtime:
    type: integer
    minimum: 30
    default: 2880
    description: the longest runtime in minutes a job may ask for (the partition's time
      limit); a run expected to take longer is split into segments, one job each
  scales:
    type: object
    minProperties: 1
    additionalProperties:
      $ref: "#/$defs/scale"
$defs:
  rate:
    type: number
    exclusiveMinimum: 0
  scale:
    type: object
    additionalProperties: false
    required: [N, N_large, dt, integrator, contact_tolerance, seed, warmup_strain,
               production_strain, sample_interval, gammadots, alphas, alphas_wz, phis,
               phi_scan, phi_J, mu_capped, chain_init, cost]
    properties:
      N: {type: integer, minimum: 8, multipleOf: 2, description: particles per run}
      N_large: {type: integer, minimum: 8, multipleOf: 2,
                description: particles of the runs for the wz panel (fig 11c)}
      dt: {type: number, exclusiveMinimum: 0, description: time step in t0}
      integrator: {enum: [heun, verlet]}
      contact_tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.1}
      seed: {type: integer, minimum: 0}
      warmup_strain: {type: number, minimum: 0,
                      description: discarded strain of a run from a fresh, relaxed start}
      warmup_strain_chained:
        type: number
        minimum: 0
        description: >-
          discarded strain of a run that starts from the steady state at the next
          higher rate (chain_init); default warmup_strain
      production_strain: {type: number, exclusiveMinimum: 0}
      sample_interval: {type: number, exclusiveMinimum: 0}
      gammadots:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/rate"}
        description: >-
          the shear-rate ladder, any order: every run at phi_J(alpha) (the
          gammadot -> 0 fits) has all of it
      sweep_gammadots:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/rate"}
        description: >-
          rates of the panels drawn against phi (a subset of gammadots; default
          all of them); needs phi_J of 1.0 and 1.02 configured
      scan_gammadots:
        type: array
        minItems: 4
        uniqueItems: true
        items: {$ref: "#/$defs/rate"}
        description: >-
          rates of the phi_J scans: the highest entries of gammadots (default all
          of them; at least 4 for the local fits of analysis/jamming.py)
      alphas:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 1}
        description: aspect ratios; must contain 1.0 and 1.02
      alphas_wz:
        type: array
        uniqueItems: true
        items: {type: number, minimum: 1}
        description: aspect ratios of the large-N runs for fig 11c
      phis:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        description: densities of the panels drawn against phi (alpha 1.00 and 1.02)
      phi_scan:
        type: array
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        description: densities scanned to find phi_J(alpha) where it is not configured
      phi_J:
        type: object
        description: configured jamming densities, keyed by alpha as a string ("1.02")
        additionalProperties: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        propertyNames: {pattern: "^[0-9]+(\\.[0-9]+)?$"}
      mu_capped: {type: number, exclusiveMinimum: 0,
                  description: the finite cap of fig 7}
      chain_init: {type: boolean,
                   description: start each run from the steady state at the next higher rate}
      cost: {$ref: "#/$defs/cost"}
      accuracy: {$ref: "#/$defs/accuracy"}
      threads:
        type: object
        additionalProperties: false
        required: [most, from_hours]
        description: >-
          threads of the long runs: a run expected to take more than from_hours on
          one thread asks for the count of at most `most` whose measured speed-up
          (thread_speedups of the speed file) is best; every other run, one
        properties:
          most: {type: integer, minimum: 1, maximum: 64}
          from_hours: {type: number, minimum: 0}
      replicas_check:
        type: object
        additionalProperties: false
        required: [replicas]
        description: >-
          the replicas check (snakemake replicas_check): fig 11c's scenes once at
          N_large and as this many replicas of N (docs/replicas.md)
        properties:
          replicas: {type: integer, minimum: 2, maximum: 999}
      error_check:
        type: object
        additionalProperties: false
        required: [replicas, scenes]
        description: >-
          the error check (snakemake error_check): each scene as this many independent
          replicas; the spread of their means against the errors each run reports
          (docs/errors.md)
        properties:
          replicas: {type: integer, minimum: 3, maximum: 999}
          scenes:
            type: array
            minItems: 1
            items:
              type: object
              additionalProperties: false
              required: [alpha, phi, gammadot]
              properties:
                alpha: {type: number, minimum: 1.0}
                phi: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
                gammadot: {type: number, exclusiveMinimum: 0}
      replicas:
        type: object
        additionalProperties: false
        description: >-
          independent replicas of each scene of a role (default 1 each): replica k
          runs with seed + k and starts from replica k at the next higher rate;
          the datasets hold their ensemble mean, with an error from their spread
          (docs/model.md, "Replicas")
        properties:
          ladder: {type: integer, minimum: 1, maximum: 999,
                   description: "the rate ladders at phi_J(alpha) and fig 9b's common density"}
          wz: {type: integer, minimum: 1, maximum: 999,
               description: "fig 11c's ladders (alphas_wz at N_large)"}
          sweeps: {type: integer, minimum: 1, maximum: 999,
                   description: "the density sweeps (figs 2, 3, 4, 7, 10)"}
          scans: {type: integer, minimum: 1, maximum: 999,
                  description: "the phi_J scans"}
      ensemble_production:
        type: boolean
        default: false
        description: >-
          each of a scene's K replicas produces production_strain / K (the
          ensemble produces what one run would, its error that of one run; each
          replica keeps its whole warm-up); the roles of N (ladder, sweeps, scans)
          then need one count, since they share runs (docs/replicas.md)
      wall_time_target_days:
        type: number
        exclusiveMinimum: 0
        description: >-
          the critical path `estimate` plans for: it prints the fewest replicas
          (with ensemble_production) whose plan finishes within it, and their CPU
          hours (docs/replicas.md, "Choosing K")
  accuracy:
    type: object
    description: >-
      strains decided by accuracy (docs/stopping.md, "In the workflow"); absent: the
      fixed warmup_strain(s) and production_strain
    additionalProperties: false
    properties:
      check_every:
        type: number
        exclusiveMinimum: 0
        default: 0.1
        description: strain between two checks of the rules (--check-every)
      warmup:
        type: object
        description: end the warm-up at the steady state (--warmup auto, MSER-5 and a drift test)
        additionalProperties: false
        required: [min_strain, max_strain, observables]
        properties:
          min_strain: {type: number, minimum: 0, description: strain always discarded}
          max_strain: {type: number, exclusiveMinimum: 0,
                       description: the most discarded from a fresh start}
          max_strain_chained: {type: number, exclusiveMinimum: 0,
                               description: the most discarded from the next higher rate's
                                 steady state (default max_strain)}
          observables:
            type: array
            minItems: 1
            items: {type: string, pattern: "^[A-Za-z0-9_]+$"}
            description: scalar series whose steady state is sought (p, sigma, ...)
      production:
        type: object
        description: >-
          target errors of the production, per class of run: N (the runs at N, read by
          every figure) and N_large (the runs at N_large, fig 11c; only where N_large
          differs from N); a class not given keeps production_strain
        additionalProperties: false
        properties:
          N: {$ref: "#/$defs/production_targets"}
          N_large: {$ref: "#/$defs/production_targets"}
  production_targets:
    type: object
    additionalProperties: false
    required: [targets, min_strain, max_strain]
    properties:
      targets:
        type: object
        minProperties: 1
        description: >-
          target error per summary value (engine.measure.SUMMARY): a number (absolute)
          or a percentage string ("2%", relative to the value); all must be met
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          oneOf:
            - {type: number, exclusiveMinimum: 0}
            - {type: string, pattern: "^[0-9]+(\\.[0-9]+)?([eE][-+]?[0-9]+)?%$"}
      min_strain: {type: number, minimum: 0, description: the shortest production}
      max_strain: {type: number, exclusiveMinimum: 0, description: the longest production}
  cost:
    type: object
    description: >-
      the cost-accuracy study (`snakemake cost`): one reference scene at alpha and phi
      (default its configured phi_J); every run differs from the tight reference in one setting
    additionalProperties: false
    required: [alpha, gammadot, warmup_strain, sample_interval, reference, vary]
    properties:
      alpha: {type: number, minimum: 1,
              description: aspect ratio of the scene (its density is phi, else the configured phi_J)}
      phi:
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        description: >-
          the scene's density; default the configured phi_J(alpha) (needed where
          phi_J(alpha) is determined by a scan)
      gammadot: {$ref: "#/$defs/rate"}
      warmup_strain: {type: number, minimum: 0}
      sample_interval: {type: number, exclusiveMinimum: 0}
      replicas:
        type: integer
        minimum: 1
        default: 1
        description: >-
          independent runs (seeds seed, seed + 1, ...) of every systematic setting and
          of the reference, averaged: K replicas of strain S (in standard strains)
          resolve a systematic error of 2 sqrt(2 / (K S)) standard errors
          (docs/cost-study.md)
      seed:
        type: integer
        minimum: 0
        description: the first replica's seed (default the scale's seed)
      reference:
        type: object
        additionalProperties: false
        required: [dt, integrator, contact_tolerance, strain, N]
        properties:
          dt: {type: number, exclusiveMinimum: 0}
          integrator: {enum: [heun, verlet]}
          contact_tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.1}
          strain: {type: number, exclusiveMinimum: 0, description: production strain}
          N: {type: integer, minimum: 8, multipleOf: 2}
      vary:
        type: object
        additionalProperties: false
        required: [dt, contact_tolerance, strain, N]
        properties:
          dt:
            type: array
            minItems: 4
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0}
            description: time steps, run with each integrator (heun, verlet)
          contact_tolerance:
            type: array
            minItems: 4
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 0.1}
          strain:
            type: array
            minItems: 4
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0}
            description: production strains (the statistical series)
          N:
            type: array
            minItems: 3
            uniqueItems: true
            items: {type: integer, minimum: 8, multipleOf: 2}
