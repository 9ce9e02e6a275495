# One rule runs every simulation: the engine's command line on one scene.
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
        wall=lambda wc, resources: (
            f"--max-wall-time {max(60, 60 * resources.runtime - 300)}"
            if config.get("wall_limit", False) else ""),
        dt=S["dt"],
        integrator=S["integrator"],
        tolerance=S["contact_tolerance"],
        seed=S["seed"],
        warmup=S["warmup_strain"],
        strain=S["production_strain"],
        interval=S["sample_interval"],
    shell:
        "NUMBA_NUM_THREADS={threads} {params.python} -m engine run --quiet"
        " --alpha {wildcards.alpha} --phi {wildcards.phi} --gammadot {wildcards.gammadot}"
        " --mu {wildcards.mu} --N {wildcards.N} --dt {params.dt}"
        " --integrator {params.integrator} --contact-tolerance {params.tolerance}"
        " --seed {params.seed} --warmup-strain {params.warmup} --strain {params.strain}"
        " --sample-interval {params.interval} {params.wall}"
        " {params.init} --out {output} > {log} 2>&1"
