# Shear-driven jamming of spheroids: every figure from simulations, end to end.
#
#   snakemake --cores 2                          # all figures, default (quick) scale
#   snakemake --cores 2 fig4                     # one figure and only its runs
#   snakemake --cores 2 --config scale=smoke     # tiny runs, whole DAG
#   snakemake --cores 2 cost                     # the cost-accuracy study
#   snakemake --cores 2 compare                  # results against the study's
#   snakemake --cores 1 estimate --config scale=paper   # CPU hours, nothing run
#   snakemake --report report.html --config scale=smoke  # after a build: figures,
#                                                # captions, cost study in one HTML
#
# Rules live in workflow/rules/; the code they call is the installed package
# (engine/, analysis/, figures/).

import os

from snakemake.utils import min_version

min_version("8.0")  # the lower bound of snakemake in pyproject.toml


configfile: os.path.join(workflow.basedir, "config.yaml")


report: "workflow/report/workflow.rst"


# Helpers, one file per concern (docs/layout.md), then the rules.
include: "workflow/rules/config.smk"
include: "workflow/rules/paths.smk"
include: "workflow/rules/figure_runs.smk"
include: "workflow/rules/cluster.smk"
include: "workflow/rules/accuracy.smk"
include: "workflow/rules/run_command.smk"
include: "workflow/rules/sources.smk"
include: "workflow/rules/cost_plan.smk"
include: "workflow/rules/estimate.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/analyse.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/cost.smk"


rule all:
    default_target: True
    input:
        expand("results/{scale}/figures/{figure}.{ext}", scale=SCALE, figure=FIGURES,
               ext=["pdf", "png"]),
        f"results/{SCALE}/runs.nc",
        f"results/{SCALE}/extrapolations.nc",
        f"results/{SCALE}/phi_J.nc",
        rules.cost.input,
        rules.compare.output,
