# From run files to datasets: aggregation, phi_J, extrapolation to gammadot -> 0,
# and the comparison of the results with the study's (analysis/study.yaml).
#
# Each figure gets its own aggregate of exactly the runs it needs, so a figure
# target runs only its own simulations; runs.nc, extrapolations.nc and
# phi_J.nc hold everything of the scale. Every rule has the analysis package's
# sources as inputs (ANALYSIS_SOURCES, sources.smk): editing analysis/ reruns the
# datasets and what is drawn from them.

import json
import os


rule aggregate_figure:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs=lambda wc: unique(runs_for(wc.figure)),
        code=ANALYSIS_SOURCES,
    output:
        "results/{scale}/datasets/{figure}-runs.nc",
    log:
        "results/{scale}/logs/aggregate-{figure}.log",
    shell:
        "$SHEARJAM_PYTHON -m analysis aggregate {output} {input.runs} > {log} 2>&1"


rule aggregate_all:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs=lambda wc: all_runs(),
        code=ANALYSIS_SOURCES,
    output:
        "results/{scale}/runs.nc",
    log:
        "results/{scale}/logs/aggregate.log",
    shell:
        "$SHEARJAM_PYTHON -m analysis aggregate {output} {input.runs} > {log} 2>&1"


rule extrapolate_figure:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs="results/{scale}/datasets/{figure}-runs.nc",
        code=ANALYSIS_SOURCES,
    output:
        "results/{scale}/datasets/{figure}-extrapolations.nc",
    log:
        "results/{scale}/logs/extrapolate-{figure}.log",
    shell:
        "$SHEARJAM_PYTHON -m analysis extrapolate {input.runs} {output} > {log} 2>&1"


rule extrapolate_all:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs="results/{scale}/runs.nc",
        code=ANALYSIS_SOURCES,
    output:
        "results/{scale}/extrapolations.nc",
    log:
        "results/{scale}/logs/extrapolate.log",
    shell:
        "$SHEARJAM_PYTHON -m analysis extrapolate {input.runs} {output} > {log} 2>&1"


checkpoint phi_J:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs=lambda wc: phi_J_runs(float(wc.alpha)),
        code=ANALYSIS_SOURCES,
    output:
        "results/{scale}/phi_J/alpha~{alpha}.nc",
    log:
        "results/{scale}/logs/phi_J-alpha~{alpha}.log",
    params:
        configured=json.dumps({str(k): v for k, v in S["phi_J"].items()}),
    shell:
        "$SHEARJAM_PYTHON -m analysis phi-j --alpha {wildcards.alpha}"
        " --configured-json '{params.configured}' --out {output} {input.runs}"
        " > {log} 2>&1"


rule phi_J_all:
    conda:
        "../envs/shearjam.yaml"
    input:
        phi_J=lambda wc: [phi_J_path(a)
                          for a in sorted(set(S["alphas"]) | set(S["alphas_wz"]))],
        code=ANALYSIS_SOURCES,
    output:
        "results/{scale}/phi_J.nc",
    log:
        "results/{scale}/logs/phi_J.log",
    shell:
        "$SHEARJAM_PYTHON -m analysis merge-phi-j {output} {input.phi_J} > {log} 2>&1"


# The `compare` target itself (no wildcards): the table of our results against
# every number and trend of the study, for this scale.
rule compare:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs=f"results/{SCALE}/runs.nc",
        extrapolations=f"results/{SCALE}/extrapolations.nc",
        phi_J=f"results/{SCALE}/phi_J.nc",
        study=os.path.join(workflow.basedir, "analysis", "study.yaml"),
        code=ANALYSIS_SOURCES,
    output:
        csv=f"results/{SCALE}/comparison.csv",
        md=report(f"results/{SCALE}/comparison.md", caption="../report/comparison.rst",
                  category="Comparison with the study"),
    log:
        f"results/{SCALE}/logs/compare.log",
    params:
        scale=SCALE,
    shell:
        "$SHEARJAM_PYTHON -m analysis compare --runs {input.runs}"
        " --extrapolations {input.extrapolations} --phi-j {input.phi_J}"
        " --study {input.study} --scale {params.scale} --csv {output.csv}"
        " --md {output.md} > {log} 2>&1"


# The replicas check (docs/replicas.md): fig 11c's scenes at N_large against
# the ensemble of replicas at N, side by side, for scales with a
# replicas_check block (`snakemake --cores 2 replicas_check --config scale=check`).
rule replicas_check:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs=lambda wc: [scene_path(s) for s in
                         plan_runs.replicas_check_scenes(SCALE_PLAN, phi_J_of)],
        code=ANALYSIS_SOURCES,
    output:
        csv=f"results/{SCALE}/replicas-check.csv",
        md=f"results/{SCALE}/replicas-check.md",
    log:
        f"results/{SCALE}/logs/replicas-check.log",
    params:
        N_large=S["N_large"],
        N=S["N"],
    shell:
        "$SHEARJAM_PYTHON -m analysis replicas-check --N-large {params.N_large}"
        " --N {params.N} --csv {output.csv} --md {output.md} {input.runs} > {log} 2>&1"


# The error check (docs/errors.md): K seeds of chosen scenes, the spread of
# their means against the errors each run reports (the engine's blocking
# error and the Gamma-method error recomputed from the stored series), for
# scales with an error_check block (`snakemake --cores 2 error_check`).
rule error_check:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs=lambda wc: [scene_path(s) for s in plan_runs.error_check_scenes(SCALE_PLAN)],
        code=ANALYSIS_SOURCES,
    output:
        csv=f"results/{SCALE}/error-check.csv",
        nc=f"results/{SCALE}/error-check.nc",
        md=f"results/{SCALE}/error-check.md",
    log:
        f"results/{SCALE}/logs/error-check.log",
    shell:
        "$SHEARJAM_PYTHON -m analysis error-check --csv {output.csv} --nc {output.nc}"
        " --md {output.md} {input.runs} > {log} 2>&1"
