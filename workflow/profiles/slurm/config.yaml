# Snakemake profile for a Slurm cluster (snakemake-executor-plugin-slurm).
#   snakemake --profile workflow/profiles/slurm --config scale=paper
# Set your account and partition below (or with --default-resources), and
# slurm_max_runtime in config.yaml to the partition's time limit (minutes; or
# --config slurm_max_runtime=...). docs/cluster.md says how runs longer than
# that are split into segments.
#
# No `config:` here: the command line's --config would replace it. The rules
# see for themselves that a cluster executor runs the jobs and then give every
# run --max-wall-time (config wall_limit: auto).
executor: slurm
jobs: 500
retries: 3              # a job stopped at its time limit (exit 75) resumes from its checkpoint
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
group-components:
  - short_runs=30       # runs expected under 10 minutes: 30 to a submission (SHORT_RUNS_PER_JOB, cluster.smk)
default-resources:
  slurm_account: ""
  slurm_partition: ""
  mem_mb: 1000
  runtime: 60
