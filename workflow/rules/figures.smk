# One rule draws every figure from its datasets alone; fig2 ... fig11 are the
# targets. The code that draws a figure is an input (figure_sources,
# sources.smk): editing its module redraws that figure and nothing else;
# editing the shared modules (figures/common.py, figures/spec.py ...),
# analysis/ or the study's published values (analysis/study.yaml, drawn as
# references) redraws all. The PNG goes into `snakemake --report`, captioned
# per figure by workflow/report/figure.rst.

import os


rule figure:
    conda:
        "../envs/shearjam.yaml"
    input:
        runs="results/{scale}/datasets/{figure}-runs.nc",
        extrapolations="results/{scale}/datasets/{figure}-extrapolations.nc",
        phi_J=lambda wc: phi_J_inputs(wc.figure),
        code=figure_sources,
        study=os.path.join(workflow.basedir, "analysis", "study.yaml"),
    output:
        pdf="results/{scale}/figures/{figure}.pdf",
        png=report("results/{scale}/figures/{figure}.png",
                   caption="../report/figure.rst", category="Figures",
                   labels={"figure": "{figure}"}),
    log:
        "results/{scale}/logs/{figure}.log",
    shell:
        "$SHEARJAM_PYTHON -m figures {wildcards.figure} --runs {input.runs}"
        " --extrapolations {input.extrapolations} --phi-j {input.phi_J}"
        " --pdf {output.pdf} --png {output.png} > {log} 2>&1"


for _figure in FIGURES:

    rule:
        name:
            _figure
        input:
            f"results/{SCALE}/figures/{_figure}.pdf",
            f"results/{SCALE}/figures/{_figure}.png",
