# One rule runs every simulation of the grid: the engine's command line
# (ENGINE_RUN, common.smk) on one scene; the cost study's runs (cost.smk) use
# the same command with their own settings.
#
# The checkpoint (<out>.checkpoint.npz, not a declared output) survives a
# failed or timed-out job, so a retry resumes instead of starting over. With
# `--config wall_limit=true` (the Slurm profile sets it) runs stop cleanly five
# minutes before their time limit with --max-wall-time and exit 75, which
# Snakemake treats as a failure to retry.

rule run:
    conda:
        "../envs/shearjam.yaml"
    input:
        init=init_from,
    output:
        RUN_PATH,
    log:
        "results/{scale}/logs/runs/alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/mu~{mu}/N~{N}.log",
    benchmark:
        "results/{scale}/benchmarks/runs/alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/mu~{mu}/N~{N}.tsv"
    threads: 1
    group:
        short_run_group
    resources:
        runtime=expected_minutes,
        mem_mb=lambda wc: 500 + int(wc.N) // 20,
    params:
        python=PYTHON,
        init=lambda wc, input: f"--init-from {input.init}" if input.init else "",
        wall=wall_option,
        dt=S["dt"],
        integrator=S["integrator"],
        tolerance=S["contact_tolerance"],
        seed=S["seed"],
        warmup=run_warmup,
        strain=S["production_strain"],
        interval=S["sample_interval"],
    shell:
        ENGINE_RUN
