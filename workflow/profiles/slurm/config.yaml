# Snakemake profile for a Slurm cluster (snakemake-executor-plugin-slurm).
#   snakemake --profile workflow/profiles/slurm --config scale=paper
# Set your account and partition below (or with --default-resources).
executor: slurm
jobs: 500
retries: 3              # a run that hit its time limit resumes from its checkpoint
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
group-components:
  - short_runs=30       # runs expected under 10 minutes: 30 to a submission
config:
  - wall_limit=true     # runs stop 5 minutes before their limit, checkpointed
default-resources:
  slurm_account: ""
  slurm_partition: ""
  mem_mb: 1000
  runtime: 60
