# Every simulation of the grid: the engine's command line (ENGINE_RUN,
# run_command.smk) on one scene; the cost study's runs (cost.smk) use the same
# command with their own settings.
#
# A run expected to take longer than one job may (slurm_max_runtime) is split
# into K jobs (docs/cluster.md): segment k < K runs up to step floor(k S / K) of
# the run's S steps and leaves its state in a temporary .segment~k-of-K.npz; the
# next job resumes from it and the last writes the run file, bit for bit what
# one uninterrupted run writes. A run that fits in one
# job is the rule `run` alone.
#
# A job's checkpoint (<out>.checkpoint.npz, not a declared output) survives a
# failed or timed-out job, so a retry resumes instead of starting over. Under a
# cluster executor (config wall_limit) jobs stop cleanly five minutes before
# their time limit with --max-wall-time and exit 75, which Snakemake treats as a
# failure to retry.
#
# Results follow code: the engine's source hash is a param, so a change of the
# engine reruns the runs (docs/cluster.md).

#: The params the two rules share: the scale's settings and the engine's code.
GRID_RUN_PARAMS = dict(
    engine_source=ENGINE_SOURCE, dt=S["dt"], integrator=S["integrator"],
    tolerance=S["contact_tolerance"], seed=run_seed, warmup=run_warmup,
    strain=run_production, interval=S["sample_interval"], accuracy=accuracy_options)


rule run:
    conda:
        "../envs/shearjam.yaml"
    input:
        init=init_from,
        previous=last_segment,
    output:
        RUN_PATH,
    log:
        f"results/{{scale}}/logs/runs/{RUN_NAME}.log",
    benchmark:
        f"results/{{scale}}/benchmarks/runs/{RUN_NAME}.tsv"
    threads: run_threads
    group:
        short_run_group
    resources:
        runtime=expected_minutes,
        mem_mb=run_mem_mb,
    params:
        init=start_options,
        wall=wall_option,
        **GRID_RUN_PARAMS,
    shell:
        ENGINE_RUN


rule run_segment:
    conda:
        "../envs/shearjam.yaml"
    input:
        init=init_from,
        previous=previous_segment,
    output:
        temp(SEGMENT_PATH),
    log:
        f"results/{{scale}}/logs/runs/{RUN_NAME}.segment~{{segment}}-of-{{segments}}.log",
    benchmark:
        f"results/{{scale}}/benchmarks/runs/{RUN_NAME}.segment~{{segment}}-of-{{segments}}.tsv"
    threads: run_threads
    resources:
        runtime=expected_minutes,
        mem_mb=run_mem_mb,
    params:
        init=start_options,
        wall=segment_stop_options,
        **GRID_RUN_PARAMS,
    shell:
        ENGINE_RUN
