# From run files to datasets: aggregation, phi_J, extrapolation to gammadot -> 0.
#
# Each figure gets its own aggregate of exactly the runs it needs, so a figure
# target runs only its own simulations; runs.nc, extrapolations.nc and
# phi_J.nc hold everything of the scale.


rule aggregate_figure:
    conda:
        "../envs/shearjam.yaml"
    input:
        lambda wc: unique(runs_for(wc.figure)),
    output:
        "results/{scale}/datasets/{figure}-runs.nc",
    log:
        "results/{scale}/logs/aggregate-{figure}.log",
    params:
        python=PYTHON,
    shell:
        "{params.python} -m analysis aggregate {output} {input} > {log} 2>&1"


rule aggregate_all:
    conda:
        "../envs/shearjam.yaml"
    input:
        lambda wc: all_runs(),
    output:
        "results/{scale}/runs.nc",
    log:
        "results/{scale}/logs/aggregate.log",
    params:
        python=PYTHON,
    shell:
        "{params.python} -m analysis aggregate {output} {input} > {log} 2>&1"


rule extrapolate_figure:
    conda:
        "../envs/shearjam.yaml"
    input:
        "results/{scale}/datasets/{figure}-runs.nc",
    output:
        "results/{scale}/datasets/{figure}-extrapolations.nc",
    log:
        "results/{scale}/logs/extrapolate-{figure}.log",
    params:
        python=PYTHON,
    shell:
        "{params.python} -m analysis extrapolate {input} {output} > {log} 2>&1"


rule extrapolate_all:
    conda:
        "../envs/shearjam.yaml"
    input:
        "results/{scale}/runs.nc",
    output:
        "results/{scale}/extrapolations.nc",
    log:
        "results/{scale}/logs/extrapolate.log",
    params:
        python=PYTHON,
    shell:
        "{params.python} -m analysis extrapolate {input} {output} > {log} 2>&1"


checkpoint phi_J:
    conda:
        "../envs/shearjam.yaml"
    input:
        lambda wc: phi_J_runs(float(wc.alpha)),
    output:
        "results/{scale}/phi_J/alpha~{alpha}.nc",
    log:
        "results/{scale}/logs/phi_J-alpha~{alpha}.log",
    params:
        python=PYTHON,
        configured=json.dumps({str(k): v for k, v in S["phi_J"].items()}),
    shell:
        "{params.python} -m analysis phi-j --alpha {wildcards.alpha}"
        " --configured-json '{params.configured}' --out {output} {input} > {log} 2>&1"


rule phi_J_all:
    conda:
        "../envs/shearjam.yaml"
    input:
        lambda wc: [phi_J_path(a) for a in sorted(set(S["alphas"]) | set(S["alphas_wz"]))],
    output:
        "results/{scale}/phi_J.nc",
    log:
        "results/{scale}/logs/phi_J.log",
    params:
        python=PYTHON,
    shell:
        "{params.python} -m analysis merge-phi-j {output} {input} > {log} 2>&1"
