# What one run's job executes: where it starts (the next higher rate's steady
# state, the previous segment), where it stops, and the engine's command line
# that every simulation rule (simulate.smk, cost.smk) shares.


def last_segment(wildcards):
    """The segment the run file's job continues from (none for a run that
    fits in one job)."""
    count = segment_count(wildcards)
    return [segment_path(wildcards, count - 1, count)] if count > 1 else []


def previous_segment(wildcards):
    """The segment a segment continues from (none for the first)."""
    segment = int(wildcards.segment)
    return ([segment_path(wildcards, segment - 1, wildcards.segments)] if segment > 1
            else [])


def start_options(wildcards, input):
    """Where a run's job starts: --init-from (the next higher rate's steady
    state) and --resume-from (the previous segment)."""
    options = [f"--init-from {input.init}"] if input.init else []
    if input.previous:
        options.append(f"--resume-from {input.previous}")
    return " ".join(options)


def segment_stop_options(wildcards, resources):
    """Where a segment's job stops: at step k/K of the run, or earlier at its
    time limit (wall_option)."""
    return " ".join(filter(None, (
        wall_option(wildcards, resources),
        f"--stop-at-fraction {wildcards.segment}/{wildcards.segments}")))


#: The engine's command line for one run, shared by every simulation rule.
#: A rule using it has the wildcards alpha, phi, gammadot, mu, N and the params
#: python, dt, integrator, tolerance, seed, warmup, strain, interval, accuracy
#: (the options of accuracy-decided strains: accuracy_options, or ""), wall
#: (where the job stops: wall_option, and a segment's --stop-at-fraction) and
#: init (where it starts: --init-from, --resume-from, or "").
ENGINE_RUN = (
    "NUMBA_NUM_THREADS={threads} $SHEARJAM_PYTHON -m engine run"
    " --alpha {wildcards.alpha} --phi {wildcards.phi} --gammadot {wildcards.gammadot}"
    " --mu {wildcards.mu} --N {wildcards.N} --dt {params.dt}"
    " --integrator {params.integrator} --contact-tolerance {params.tolerance}"
    " --seed {params.seed} --warmup-strain {params.warmup} --strain {params.strain}"
    " --sample-interval {params.interval} {params.accuracy} {params.wall}"
    " {params.init} --out {output} > {log} 2>&1")
#: Appended to ENGINE_RUN where a numerical instability (exit 3) is a result:
#: the engine's message is recorded in a marker file in place of the output.
RECORD_UNSTABLE = (
    " || {{ status=$?; [ $status -eq 3 ] && $SHEARJAM_PYTHON -m analysis"
    " record-unstable --log {log} --out {output} >> {log} 2>&1; }}")
