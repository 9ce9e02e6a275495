# What accuracy costs in time, and what a scale will cost before it runs.
#
#   snakemake --cores 2 cost                         # the cost-accuracy study
#   snakemake --cores 1 estimate --config scale=paper   # CPU hours, nothing run
#
# The study (config: scales.<scale>.cost): one reference scene (alpha at its
# configured phi_J); every run differs from the tight reference in one
# setting. A run's path holds all its settings, so a variant that equals the
# reference is the reference run (run once). With cost.replicas = K every
# systematic setting and the reference run K times, seeds cost.seed,
# cost.seed + 1, ... (the seed~ level of the path); the table combines them
# (analysis/cost.py). Runs use the grid's command line
# (ENGINE_RUN); a time step the engine refuses as unstable (exit 3) is
# recorded as an "unstable" point instead of failing the target. The table,
# the choice of defaults and the figure come from analysis/cost.py and
# figures/cost.py; the helpers are in cost_plan.smk (cost_plan, cost_path) and
# estimate.smk (estimate_text).

import json
import os


rule cost_run:
    conda:
        "../envs/shearjam.yaml"
    output:
        COST_RUN_PATH,
    log:
        COST_LOG_PATH,
    benchmark:
        COST_BENCHMARK_PATH
    threads: 1
    group:
        lambda wc: short_run_group(wc, cost_expected_minutes)
    resources:
        runtime=cost_expected_minutes,
        mem_mb=run_mem_mb,
    params:
        init="",
        wall=wall_option,
        dt=lambda wc: wc.dt,
        integrator=lambda wc: wc.integrator,
        tolerance=lambda wc: wc.tolerance,
        seed=lambda wc: wc.seed,
        warmup=C["warmup_strain"],
        strain=lambda wc: wc.strain,
        interval=C["sample_interval"],
        accuracy="",
    shell:
        COST_ENGINE_RUN

import json
import os


rule cost_table:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs=lambda wc: cost_runs(),
        reference=lambda wc: cost_paths(cost_settings()),
    output:
        csv=report("results/{scale}/cost.csv", caption="../report/cost-table.rst",
                   category="Cost study", labels={"result": "table"}),
        summary=report("results/{scale}/cost-summary.md",
                       caption="../report/cost-summary.rst", category="Cost study",
                       labels={"result": "summary"}),
    log:
        "results/{scale}/logs/cost-table.log",
    params:
        plan=lambda wc: json.dumps(cost_plan()),
        standard=S["production_strain"],
        current=json.dumps({"dt": S["dt"], "integrator": S["integrator"],
                            "contact_tolerance": S["contact_tolerance"]}),
    shell:
        "$SHEARJAM_PYTHON -m analysis cost-table --plan '{params.plan}'"
        " --reference {input.reference} --standard-strain {params.standard}"
        " --current '{params.current}' --csv {output.csv} --summary {output.summary}"
        " > {log} 2>&1"


rule cost_figure:
    conda:
        "../envs/shearjam.yaml"
    input:
        table="results/{scale}/cost.csv",
        code=os.path.join(workflow.basedir, "figures", "cost.py"),
        style=os.path.join(workflow.basedir, "figures", "common.py"),
    output:
        pdf="results/{scale}/figures/cost.pdf",
        png=report("results/{scale}/figures/cost.png",
                   caption="../report/cost-figure.rst", category="Cost study",
                   labels={"result": "figure"}),
    log:
        "results/{scale}/logs/cost-figure.log",
    shell:
        "$SHEARJAM_PYTHON -m figures cost --table {input.table}"
        " --pdf {output.pdf} --png {output.png} > {log} 2>&1"


rule cost:
    input:
        f"results/{SCALE}/cost.csv",
        f"results/{SCALE}/figures/cost.pdf",
        f"results/{SCALE}/figures/cost.png",


# The study's headline (docs/replicas.md, README): the ladders at phi_J of
# alpha 1.00 and 1.02 (plan.runs.headline_scenes: fig 8's runs), their fits
# to gammadot -> 0 and fig 8.
rule headline:
    input:
        f"results/{SCALE}/datasets/fig8-extrapolations.nc",
        f"results/{SCALE}/figures/fig8.pdf",


rule estimate:
    localrule: True
    log:
        f"results/{SCALE}/logs/estimate.log",
    run:
        text = estimate_text()
        print(text, flush=True)
        with open(log[0], "w") as handle:
            handle.write(text + "\n")
