# Cluster resources policy: the runtime each job asks for (from the measured
# engine speed), the split of a long run into segments, the batching of short
# runs, the memory of a run's job, and the time limit a run stops before
# (docs/cluster.md).

import math
import os

from analysis import cost as cost_model
from plan import schedule as plan_schedule


# Measured engine speed (particle-steps per CPU second), one file for every
# estimate: the runtimes asked of a cluster here and `snakemake estimate`.
ENGINE_SPEED_FILE = config.get("engine_speed", "workflow/engine_speed.yaml")
SPEED = cost_model.load_speed(ENGINE_SPEED_FILE if os.path.isabs(ENGINE_SPEED_FILE)
                              else os.path.join(workflow.basedir, ENGINE_SPEED_FILE))


#: The longest runtime (minutes) any job asks for: the cluster partition's
#: time limit. A run expected to take longer is split into segments.
SLURM_MAX_RUNTIME = config["slurm_max_runtime"]


def strain_seconds(wildcards, warmup, strain, threads=1):
    """Expected wall seconds of a grid run of ``warmup`` + ``strain`` on
    ``threads`` threads (analysis.cost: steps times N over the measured
    speed and speed-up)."""
    return SPEED.run_seconds(
        float(wildcards.alpha), int(wildcards.N), float(wildcards.gammadot), S["dt"],
        S["integrator"], warmup, strain, threads)


def run_threads(wildcards):
    """Threads of a grid run's jobs (plan.schedule.threads_for): more than
    one only for a run longer than the scale's threads.from_hours on one
    thread, where two or more measured threads pay."""
    seconds = strain_seconds(wildcards, *longest_strains(wildcards))
    return plan_schedule.threads_for(
        seconds, lambda n: SPEED.speedup(float(wildcards.alpha), S["integrator"], n),
        SCALE_PLAN.most_threads, 3600 * SCALE_PLAN.threads_from_hours)


def longest_run_seconds(wildcards):
    """Wall seconds of one run of the grid at the longest strains it may
    take (accuracy.smk, longest_strains: the planned ones where they are
    fixed) on its threads: what its jobs ask for and what its segments cut."""
    return strain_seconds(wildcards, *longest_strains(wildcards), run_threads(wildcards))


def segments_for(seconds):
    """The fewest segments (jobs run one after another) of a run of
    ``seconds`` such that each asks for at most SLURM_MAX_RUNTIME minutes."""
    usable = SLURM_MAX_RUNTIME - cost_model.RUNTIME_OVERHEAD_MINUTES
    count = max(1, math.ceil(cost_model.RUNTIME_SAFETY * seconds / 60 / usable))
    while cost_model.expected_minutes(seconds / count) > SLURM_MAX_RUNTIME:
        count += 1
    return count


def segment_count(wildcards):
    return segments_for(longest_run_seconds(wildcards))


def run_mem_mb(wildcards):
    """Memory (MB) to ask for one run's job, of the grid or of the cost study:
    500 MB plus 50 kB a particle."""
    return 500 + int(wildcards.N) // 20


#: The shortest runtime (minutes) a job asks for: the first job of a kind of
#: scene compiles the engine's kernels (about 40 s a variant on a cold cache).
MIN_JOB_MINUTES = 5


def job_minutes(seconds):
    """Runtime to ask for a job expected to take ``seconds``: analysis.cost's
    safety factor and start-up, at least MIN_JOB_MINUTES, at most
    SLURM_MAX_RUNTIME."""
    return min(SLURM_MAX_RUNTIME,
               max(MIN_JOB_MINUTES, cost_model.expected_minutes(seconds)))


def expected_minutes(wildcards):
    """Runtime to ask for one job of a run (the run, or one of its segments)."""
    return job_minutes(longest_run_seconds(wildcards) / segment_count(wildcards))


#: Runs expected to take at most this many minutes share one cluster
#: submission (the Slurm profile bundles SHORT_RUNS_PER_JOB of them with
#: --group-components), which then asks for no more than SLURM_MAX_RUNTIME
#: even if they ran one after another (none is short below 150 minutes).
SHORT_RUNS_PER_JOB = 30
SHORT_RUN_MINUTES = min(10, SLURM_MAX_RUNTIME // SHORT_RUNS_PER_JOB)


def short_run_group(wildcards, minutes=expected_minutes):
    """Cluster group of a run: short runs are batched, long ones go alone.
    Ignored when running locally."""
    return "short_runs" if minutes(wildcards) <= SHORT_RUN_MINUTES else None


#: A run stops this long before its job's time limit (a quarter of the limit
#: for jobs under 20 minutes), to write its checkpoint and leave in time.
WALL_MARGIN_SECONDS = 300


def has_time_limit(resources):
    """Whether a job's runtime is a time limit: config wall_limit true or
    false, or `auto`: whenever a cluster executor runs the jobs. The
    submitting process sees a non-local executor and the job inside the
    allocation runs in remote mode, whatever the command line's --config. A
    dry run cannot see the executor: there a job whose resources name a Slurm
    account or partition (the Slurm profile's default resources do) is taken
    to be bound for Slurm, so that the dry run shows the commands it will run."""
    setting = config["wall_limit"]
    if setting in (True, False, "true", "false"):
        return setting in (True, "true")
    if workflow.non_local_exec or workflow.remote_exec:
        return True
    return bool(workflow.dryrun
                and {"slurm_account", "slurm_partition"} & set(resources.keys()))


def wall_option(wildcards, resources):
    """--max-wall-time: the job's time limit less WALL_MARGIN_SECONDS, where
    it has one (has_time_limit)."""
    if not has_time_limit(resources):
        return ""
    limit = 60 * int(resources.runtime)
    return f"--max-wall-time {limit - min(WALL_MARGIN_SECONDS, limit // 4)}"
