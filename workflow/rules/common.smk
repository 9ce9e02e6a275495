# Configuration, run paths and the runs each figure needs.
#
# A run is one scene: (alpha, phi, gammadot, mu, N) plus the scale's integrator
# settings. Its path is canonical and stable: numbers are always formatted the
# same way (alpha "1.02", phi "0.652", gammadot "1e-04", mu "inf" or "0.1").

import glob
import json
import math
import os
import re
import sys
import types

from snakemake.utils import validate

CONFIG_SCHEMA = os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml")


def _config_error(message):
    """Stop the workflow with one line on stderr (no traceback)."""
    print(f"error: config: {message}", file=sys.stderr)
    sys.exit(1)


def _check_config(config):
    """Refuse a configuration that breaks the schema with one line naming the
    offending key, the problem and the configuration files (Snakemake's own
    message is a multi-line dump of the schema)."""
    import jsonschema
    import yaml

    with open(CONFIG_SCHEMA) as handle:
        schema = yaml.safe_load(handle)
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(config),
                    key=lambda error: [str(p) for p in error.absolute_path])
    if errors:
        error = errors[0]
        where = ".".join(str(p) for p in error.absolute_path) or "top level"
        files = ", ".join(str(f) for f in getattr(workflow, "configfiles", [])) or "config.yaml"
        _config_error(f"{where}: {' '.join(error.message.split())} (in {files}, checked "
                      f"against workflow/schemas/config.schema.yaml)")


_check_config(config)
validate(config, CONFIG_SCHEMA)   # also fills in the schema's defaults

# The cost model (analysis/, no numba) and the figures' design facts
# (figures/spec.py, no matplotlib): importable from the repository even where
# Snakemake's interpreter did not install the package.
sys.path.insert(0, workflow.basedir)
from analysis import cost as cost_model  # noqa: E402
from figures import spec as figure_spec  # noqa: E402

SCALE = config["scale"]
if SCALE not in config["scales"]:
    _config_error(f"scale '{SCALE}' is not one of {sorted(config['scales'])}")
S = config["scales"][SCALE]
for needed in figure_spec.SWEPT_ALPHAS:
    if needed not in S["alphas"]:
        _config_error(f"scales.{SCALE}.alphas must contain {needed}")

#: The full shear-rate ladder: every run at phi_J(alpha) (the gammadot -> 0 fits)
#: and at fig 9b's common density has all of it.
RATES = sorted(S["gammadots"])
#: The rates of the panels drawn against phi (the density sweeps of alpha
#: 1.00 and 1.02, with and without the cap): a subset of the ladder.
SWEEP_RATES = sorted(S.get("sweep_gammadots", RATES))
#: The rates of the phi_J scans: the top of the ladder (so a scan run chains
#: from the same higher rate whether or not its density turns out to be
#: phi_J).
SCAN_RATES = sorted(S.get("scan_gammadots", RATES))
#: The swept aspect ratios (fig 2, 3, 4, 7, 9b, 10).
SWEPT_ALPHAS = figure_spec.SWEPT_ALPHAS


def _check_rates():
    def same(a, b):
        return math.isclose(a, b, rel_tol=1e-9)

    for name, rates in (("sweep_gammadots", SWEEP_RATES), ("scan_gammadots", SCAN_RATES)):
        stray = [g for g in rates if not any(same(g, r) for r in RATES)]
        if stray:
            _config_error(f"scales.{SCALE}.{name}: {stray[0]:g} is not one of gammadots")
    top = RATES[len(RATES) - len(SCAN_RATES):]
    if not all(same(a, b) for a, b in zip(SCAN_RATES, top)):
        _config_error(f"scales.{SCALE}.scan_gammadots must be the highest "
                      f"{len(SCAN_RATES)} of gammadots (a scan run then chains from the "
                      f"same rate whether or not its density is phi_J)")
    if SWEEP_RATES != RATES:
        for alpha in SWEPT_ALPHAS:
            if configured_phi_J(alpha) is None:
                _config_error(f"scales.{SCALE}.sweep_gammadots differs from gammadots, "
                              f"so phi_J({alpha:g}) must be configured (scales.{SCALE}.phi_J)")


def _uses_conda():
    try:
        from snakemake.settings.types import DeploymentMethod

        return DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method
    except (ImportError, AttributeError):
        return False


# Every step runs the project's code: with --use-conda the environment's
# python, else the interpreter that runs Snakemake (which has it installed).
PYTHON = "python" if _uses_conda() else sys.executable
RUN_PATH = ("results/{scale}/runs/alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/"
            "mu~{mu}/N~{N}.nc")
FIGURES = list(figure_spec.FIGURES)


wildcard_constraints:
    scale=r"[A-Za-z0-9_-]+",
    alpha=r"[0-9]+\.[0-9]{2}",
    phi=r"0\.[0-9]{3}",
    gammadot=r"[0-9]e[-+][0-9]{2}",
    mu=r"inf|[0-9]+(\.[0-9]+)?",
    N=r"[0-9]+",
    figure=r"fig[0-9]+",


def fmt_alpha(alpha):
    return f"{float(alpha):.2f}"


def fmt_phi(phi):
    return f"{float(phi):.3f}"


def fmt_rate(gammadot):
    return f"{float(gammadot):.0e}"


def fmt_mu(mu):
    return "inf" if math.isinf(float(mu)) else f"{float(mu):g}"


def run_path(alpha, phi, gammadot, mu=math.inf, N=None):
    return RUN_PATH.format(scale=SCALE, alpha=fmt_alpha(alpha), phi=fmt_phi(phi),
                           gammadot=fmt_rate(gammadot), mu=fmt_mu(mu),
                           N=S["N"] if N is None else N)


def nearest_rate(target):
    """The sweep rate nearest ``target`` on a log scale."""
    return figure_spec.nearest_rate(SWEEP_RATES, target)


def spanning_rates():
    """Lowest, middle and highest sweep rate: the scale's stand-in for fig 2's
    1e-8, 1e-6, 1e-4."""
    return sorted({SWEEP_RATES[0], SWEEP_RATES[len(SWEEP_RATES) // 2], SWEEP_RATES[-1]})


def configured_phi_J(alpha):
    for key, value in S["phi_J"].items():
        if abs(float(key) - float(alpha)) < 1e-9:
            return value
    return None


_check_rates()


def phi_J_path(alpha):
    return f"results/{SCALE}/phi_J/alpha~{fmt_alpha(alpha)}.nc"


def phi_J_of(alpha):
    """phi_J(alpha) rounded to the run grid (0.001): configured, or read from
    the determination (a checkpoint, so the DAG is re-evaluated once known)."""
    value = configured_phi_J(alpha)
    if value is None:
        import xarray as xr

        path = checkpoints.phi_J.get(scale=SCALE, alpha=fmt_alpha(alpha)).output[0]
        with xr.open_dataset(path, engine="netcdf4") as ds:
            value = float(ds["phi_J_used"].values.reshape(-1)[0])
    return round(value, 3)


def phi_J_runs(alpha):
    """Runs that determine phi_J(alpha): none if configured; else the scan
    densities at every rate, plus the spheres around their phi_J (for the
    reference exponent q of docs/model.md eq. (6.6))."""
    if configured_phi_J(alpha) is not None:
        return []
    scan = [run_path(alpha, phi, g) for phi in S["phi_scan"] for g in SCAN_RATES]
    reference_runs = [run_path(1.0, phi, g) for phi in sorted(sphere_reference_phis())
                      for g in SCAN_RATES]
    return scan + reference_runs


def sphere_reference_phis():
    """Sphere densities whose pressures give the reference exponent q of the
    equal-exponent criterion (at phi_J(1.00) and around it)."""
    reference = configured_phi_J(1.0)
    return set(S["phis"]) | ({reference} if reference is not None else set(S["phi_scan"]))


def scanned_alphas():
    """The aspect ratios whose phi_J is determined from a scan."""
    return [a for a in sorted(set(S["alphas"]) | set(S["alphas_wz"]))
            if configured_phi_J(a) is None]


def scene_rates(alpha, phi, mu, N, gammadot):
    """The shear rates run at one scene, decided from the configuration alone
    (no phi_J determination needed): the ladder at phi_J(alpha), at phi =
    FIG9_COMMON_PHI and for the large-N runs; the sweep rates on the density sweeps;
    the scan rates on the phi_J scans and the spheres' reference densities.
    A rate of the ladder that no role asks for marks a ladder run (the run
    at a determined phi_J that falls on a scan density)."""
    def near(a, b):
        return math.isclose(a, b, rel_tol=0, abs_tol=1e-9)

    rates = set()
    capped = not math.isinf(mu)
    standard_N = int(N) == int(S["N"])
    if not standard_N:
        rates |= set(RATES)
    swept = any(near(alpha, a) for a in SWEPT_ALPHAS) and any(near(phi, p) for p in S["phis"])
    if standard_N and swept and (not capped or near(alpha, 1.02)):
        rates |= set(SWEEP_RATES)
    if standard_N and not capped:
        configured = configured_phi_J(alpha)
        if configured is not None and near(phi, round(configured, 3)):
            rates |= set(RATES)
        if any(near(alpha, a) for a in SWEPT_ALPHAS) and near(phi, figure_spec.FIG9_COMMON_PHI):
            rates |= set(RATES)
        if near(alpha, 1.0) and scanned_alphas() \
                and any(near(phi, p) for p in sphere_reference_phis()):
            rates |= set(SCAN_RATES)
        if configured is None:
            on_scan = any(near(phi, p) for p in S["phi_scan"])
            rates |= set(SCAN_RATES) if on_scan else set(RATES)
    if not any(math.isclose(gammadot, g, rel_tol=1e-9) for g in rates):
        rates = set(RATES)
    return sorted(rates)


def runs_for(figure, phi_J=phi_J_of):
    """Run files a figure needs (docs/figures.md), within this scale's grid.
    ``phi_J``: the function giving phi_J(alpha) on the run grid (the estimate
    passes one that needs no simulation)."""
    a_sphere, a_ellipsoid = figure_spec.SPHERE_ALPHA, figure_spec.ELLIPSOID_ALPHA
    by_phi = lambda alphas, phis, rates, mu=math.inf: [
        run_path(a, p, g, mu) for a in alphas for p in phis for g in rates]
    sweep = SWEEP_RATES
    at_phi_J = lambda alphas, N=None: [
        run_path(a, phi_J(a), g, N=N) for a in alphas for g in RATES]
    reference = nearest_rate(figure_spec.SPHERES_REFERENCE_RATE)
    if figure == "fig2":
        return by_phi([a_sphere, a_ellipsoid], S["phis"], spanning_rates())
    if figure == "fig3":
        return (by_phi([a_sphere, a_ellipsoid], S["phis"], sweep)
                + at_phi_J([a_ellipsoid]))
    if figure == "fig4":
        dense = figure_spec.densities_from("fig4", S["phis"])
        return by_phi([a_sphere], dense, [reference]) + by_phi([a_ellipsoid], dense, sweep)
    if figure in ("fig5", "fig6"):
        return at_phi_J(S["alphas"])
    if figure == "fig7":
        dense = figure_spec.densities_from("fig7", S["phis"])
        return (by_phi([a_ellipsoid], dense, sweep)
                + by_phi([a_ellipsoid], dense, sweep, S["mu_capped"]))
    if figure == "fig8":
        return at_phi_J([a_sphere, a_ellipsoid])
    if figure == "fig9":
        return at_phi_J([a_sphere, a_ellipsoid]) + by_phi([a_sphere, a_ellipsoid],
                                                          [figure_spec.FIG9_COMMON_PHI], RATES)
    if figure == "fig10":
        loose = figure_spec.densities_from("fig10", S["phis"])
        return by_phi([a_sphere], loose, [reference]) + by_phi([a_ellipsoid], loose, sweep)
    if figure == "fig11":
        return at_phi_J(S["alphas"]) + at_phi_J(S["alphas_wz"], N=S["N_large"])
    raise ValueError(f"unknown figure {figure}")


def unique(paths):
    return sorted(set(paths))


def all_runs():
    """Every run of the scale: the figures' and the phi_J scans'."""
    scans = [path for alpha in S["alphas"] for path in phi_J_runs(alpha)]
    return unique([path for figure in FIGURES for path in runs_for(figure)] + scans)


def phi_J_inputs(figure):
    """The phi_J files a figure's dataset records (all alphas it shows)."""
    alphas = {"fig5": S["alphas"], "fig6": S["alphas"],
              "fig11": sorted(set(S["alphas"]) | set(S["alphas_wz"]))}.get(
        figure, SWEPT_ALPHAS)
    return [phi_J_path(a) for a in alphas]


def init_from(wildcards):
    """The steady state at the next higher rate of the scene's rates
    (scene_rates), if chaining is on."""
    if not S["chain_init"]:
        return []
    rate = float(wildcards.gammadot)
    rates = scene_rates(float(wildcards.alpha), float(wildcards.phi), float(wildcards.mu),
                        int(wildcards.N), rate)
    higher = [g for g in rates if g > rate * (1 + 1e-9)]
    if not higher:
        return []
    return [RUN_PATH.format(scale=wildcards.scale, alpha=wildcards.alpha,
                            phi=wildcards.phi, gammadot=fmt_rate(higher[0]),
                            mu=wildcards.mu, N=wildcards.N)]


def run_warmup(wildcards):
    """The discarded warm-up strain of a grid run: shorter when it starts from
    the steady state at the next higher rate (warmup_strain_chained) than
    from a fresh, relaxed start (warmup_strain)."""
    if init_from(wildcards):
        return S.get("warmup_strain_chained", S["warmup_strain"])
    return S["warmup_strain"]


# Measured engine speed (particle-steps per CPU second), one file for every
# estimate: the runtimes asked of a cluster here and `snakemake estimate`.
ENGINE_SPEED_FILE = config.get("engine_speed", "workflow/engine_speed.yaml")
SPEED = cost_model.load_speed(ENGINE_SPEED_FILE if os.path.isabs(ENGINE_SPEED_FILE)
                              else os.path.join(workflow.basedir, ENGINE_SPEED_FILE))


#: The longest runtime (minutes) any job asks for: the cluster partition's
#: time limit. A run expected to take longer is split into segments.
SLURM_MAX_RUNTIME = config["slurm_max_runtime"]


def run_seconds(wildcards):
    """Expected CPU seconds of one run of the grid (analysis.cost: steps times
    N over the measured speed)."""
    return SPEED.run_seconds(
        float(wildcards.alpha), int(wildcards.N), float(wildcards.gammadot), S["dt"],
        S["integrator"], run_warmup(wildcards), S["production_strain"])


def segments_for(seconds):
    """The fewest segments (jobs run one after another) of a run of
    ``seconds`` such that each asks for at most SLURM_MAX_RUNTIME minutes."""
    usable = SLURM_MAX_RUNTIME - cost_model.RUNTIME_OVERHEAD_MINUTES
    count = max(1, math.ceil(cost_model.RUNTIME_SAFETY * seconds / 60 / usable))
    while cost_model.expected_minutes(seconds / count) > SLURM_MAX_RUNTIME:
        count += 1
    return count


def segment_count(wildcards):
    return segments_for(run_seconds(wildcards))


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
    return job_minutes(run_seconds(wildcards) / segment_count(wildcards))


#: Where segment k of the K jobs of a run leaves its state (temporary: deleted
#: once the next job has used it).
SEGMENT_PATH = RUN_PATH[:-len(".nc")] + ".segment~{segment}-of-{segments}.npz"


wildcard_constraints:
    segment=r"[0-9]+",
    segments=r"[0-9]+",


def segment_path(wildcards, segment, segments):
    return SEGMENT_PATH.format(
        scale=wildcards.scale, alpha=wildcards.alpha, phi=wildcards.phi,
        gammadot=wildcards.gammadot, mu=wildcards.mu, N=wildcards.N, segment=segment,
        segments=segments)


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


#: The engine's command line for one run, shared by every simulation rule.
#: A rule using it has the wildcards alpha, phi, gammadot, mu, N and the params
#: python, dt, integrator, tolerance, seed, warmup, strain, interval, wall
#: (where the job stops: wall_option, and a segment's --stop-at-fraction) and
#: init (where it starts: --init-from, --resume-from, or "").
ENGINE_RUN = (
    "NUMBA_NUM_THREADS={threads} {params.python} -m engine run"
    " --alpha {wildcards.alpha} --phi {wildcards.phi} --gammadot {wildcards.gammadot}"
    " --mu {wildcards.mu} --N {wildcards.N} --dt {params.dt}"
    " --integrator {params.integrator} --contact-tolerance {params.tolerance}"
    " --seed {params.seed} --warmup-strain {params.warmup} --strain {params.strain}"
    " --sample-interval {params.interval} {params.wall}"
    " {params.init} --out {output} > {log} 2>&1")
#: Appended to ENGINE_RUN where a numerical instability (exit 3) is a result:
#: the engine's message is recorded in a marker file in place of the output.
RECORD_UNSTABLE = (
    " || {{ status=$?; [ $status -eq 3 ] && {params.python} -m analysis"
    " record-unstable --log {log} --out {output} >> {log} 2>&1; }}")


# ---- results follow code: the package code behind each output

def package_sources(package):
    """The Python files of one of the project's packages (engine, analysis,
    figures)."""
    return sorted(glob.glob(os.path.join(workflow.basedir, package, "*.py")))


def _engine_source_hash():
    """engine.checkpoint.source_hash(): the SHA-256 of the engine's sources
    (and analysis/statistics.py, which a run's summary uses), the code
    version a run file and a checkpoint record. The module is loaded from its
    file alone: importing the engine package would import numba here."""
    import importlib.util

    path = os.path.join(workflow.basedir, "engine", "checkpoint.py")
    spec = importlib.util.spec_from_file_location("_shearjam_engine_checkpoint", path)
    loaded = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(loaded)
    return loaded.source_hash()


#: A param of every simulation job: a change of the engine's source (its
#: content, not its mtime) reruns the runs (Snakemake's params trigger).
ENGINE_SOURCE = _engine_source_hash()
#: An input of every analysis job: editing analysis/ reruns the datasets.
ANALYSIS_SOURCES = package_sources("analysis")


def figure_sources(wildcards):
    """The code that draws a figure: its module, the figures' shared modules,
    and analysis/ (figures/common.py uses analysis.aggregate)."""
    shared = [path for path in package_sources("figures")
              if os.path.basename(path) in ("__init__.py", "__main__.py", "common.py")]
    own = os.path.join(workflow.basedir, "figures", f"{wildcards.figure}.py")
    return [own] + shared + ANALYSIS_SOURCES


# ---- plans: what a target runs, without running anything (the estimate)

def _path_regex(pattern):
    """A regex matching the paths of ``pattern``, its wildcards as groups."""
    pieces = re.split(r"\{(\w+)\}", pattern)
    return re.compile("".join(
        f"(?P<{piece}>[^/]+)" if k % 2 else re.escape(piece)
        for k, piece in enumerate(pieces)))


_RUN_PATH_RE = _path_regex(RUN_PATH)


def run_wildcards(path):
    """The wildcards of a grid run's canonical path (as the rules see them)."""
    match = _RUN_PATH_RE.fullmatch(path)
    if match is None:
        raise ValueError(f"not a run path: {path}")
    return types.SimpleNamespace(**match.groupdict())


def run_settings(path):
    """The settings of a grid run from its canonical path (for the estimate)."""
    w = run_wildcards(path)
    return {"path": path, "alpha": float(w.alpha), "phi": float(w.phi),
            "gammadot": float(w.gammadot), "mu": float(w.mu), "N": int(w.N),
            "dt": S["dt"], "integrator": S["integrator"],
            "warmup_strain": run_warmup(w), "strain": S["production_strain"]}


def with_init_chain(paths):
    """``paths`` and, with chain_init, the higher-rate runs each starts from."""
    done, todo = set(), list(paths)
    while todo:
        path = todo.pop()
        if path not in done:
            done.add(path)
            todo.extend(init_from(run_wildcards(path)))
    return sorted(done)


def estimated_phi_J(alpha):
    """phi_J(alpha) without running anything: configured, or already
    determined (its file exists), or else assumed at the middle density of the
    scan (the cost of a run does not depend on phi in the model)."""
    value = configured_phi_J(alpha)
    if value is None and os.path.isfile(phi_J_path(alpha)):
        import xarray as xr

        with xr.open_dataset(phi_J_path(alpha), engine="netcdf4") as ds:
            value = float(ds["phi_J_used"].values.reshape(-1)[0])
    if value is None:
        value = sorted(S["phi_scan"])[len(S["phi_scan"]) // 2]
    return round(value, 3)


def figure_plan(figure):
    """Every run a figure's target makes: its own, the phi_J scans behind
    the phi_J files it reads, and the rate chain below them."""
    alphas = {float(os.path.basename(p)[len("alpha~"):-len(".nc")])
              for p in phi_J_inputs(figure)}
    scans = [path for alpha in sorted(alphas) for path in phi_J_runs(alpha)]
    paths = with_init_chain(runs_for(figure, phi_J=estimated_phi_J) + scans)
    return [run_settings(path) for path in paths]


# ---- the cost-accuracy study (rules in cost.smk)

C = S["cost"]
COST_REF = C["reference"]
COST_PHI = configured_phi_J(C["alpha"])
if COST_PHI is None:
    raise ValueError(f"config: scales.{SCALE}.cost.alpha = {C['alpha']} needs a "
                     f"configured phi_J (scales.{SCALE}.phi_J)")
COST_SCENE = ("{integrator}/dt~{dt}/tolerance~{tolerance}/strain~{strain}/"
              "alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/mu~{mu}/N~{N}")
COST_RUN_PATH = f"results/{{scale}}/cost/runs/{COST_SCENE}.nc"
COST_LOG_PATH = f"results/{{scale}}/logs/cost/{COST_SCENE}.log"
COST_BENCHMARK_PATH = f"results/{{scale}}/benchmarks/cost/{COST_SCENE}.tsv"
#: A study run: the grid's command line; a run the engine stops as unstable
#: (exit 3) leaves a marker file instead of failing.
COST_ENGINE_RUN = f"{ENGINE_RUN}{RECORD_UNSTABLE}"


wildcard_constraints:
    integrator=r"heun|verlet",
    dt=r"[0-9]+(\.[0-9]+)?",
    tolerance=r"[0-9]e[-+][0-9]{2}",
    strain=r"[0-9]+(\.[0-9]+)?",


def cost_settings(series=None, value=None):
    """Settings of a run of the study: the reference, with one changed."""
    settings = {"dt": float(COST_REF["dt"]), "integrator": COST_REF["integrator"],
                "contact_tolerance": float(COST_REF["contact_tolerance"]),
                "strain": float(COST_REF["strain"]), "N": int(COST_REF["N"])}
    if series in ("dt-heun", "dt-verlet"):
        settings.update(dt=float(value), integrator=series[len("dt-"):])
    elif series == "tolerance":
        settings["contact_tolerance"] = float(value)
    elif series == "strain":
        settings["strain"] = float(value)
    elif series == "N":
        settings["N"] = int(value)
    elif series is not None:
        raise ValueError(f"unknown cost series {series}")
    return settings


def cost_path(settings):
    return COST_RUN_PATH.format(
        scale=SCALE, integrator=settings["integrator"], dt=f"{settings['dt']:g}",
        tolerance=f"{settings['contact_tolerance']:.0e}",
        strain=f"{settings['strain']:g}", alpha=fmt_alpha(C["alpha"]),
        phi=fmt_phi(COST_PHI), gammadot=fmt_rate(C["gammadot"]), mu="inf",
        N=settings["N"])


def cost_plan():
    """Every point of the study: series, value, run path, settings."""
    vary = C["vary"]
    points = [(f"dt-{integrator}", dt) for integrator in ("heun", "verlet")
              for dt in vary["dt"]]
    points += [("tolerance", tol) for tol in vary["contact_tolerance"]]
    points += [("strain", strain) for strain in vary["strain"]]
    points += [("N", N) for N in vary["N"]]
    plan = []
    for series, value in points:
        settings = cost_settings(series, value)
        plan.append({"series": series, "value": f"{value:g}", "path": cost_path(settings),
                     "settings": settings})
    return plan


def cost_runs():
    return unique([cost_path(cost_settings())] + [p["path"] for p in cost_plan()])


def cost_run_settings(entry):
    """A study run in the estimate's terms."""
    s = entry["settings"]
    return {"path": entry["path"], "alpha": C["alpha"], "N": s["N"],
            "gammadot": C["gammadot"], "dt": s["dt"], "integrator": s["integrator"],
            "warmup_strain": C["warmup_strain"], "strain": s["strain"]}


def cost_expected_minutes(wildcards):
    """A study run is one job (not split into segments): one that needs more
    than SLURM_MAX_RUNTIME goes on through the retries (--max-wall-time, exit
    75, resume)."""
    return job_minutes(SPEED.run_seconds(
        float(wildcards.alpha), int(wildcards.N), float(wildcards.gammadot),
        float(wildcards.dt), wildcards.integrator, C["warmup_strain"],
        float(wildcards.strain)))


def estimate_text():
    """Expected CPU hours of every figure, the study and the whole scale."""
    plan = {figure: figure_plan(figure) for figure in FIGURES}
    plan["cost"] = [cost_run_settings(p) for p in cost_plan()] + [
        cost_run_settings({"path": cost_path(cost_settings()),
                           "settings": cost_settings()})]
    assumed = [a for a in sorted(set(S["alphas"]) | set(S["alphas_wz"]))
               if configured_phi_J(a) is None and not os.path.isfile(phi_J_path(a))]
    assumptions = []
    if assumed:
        assumptions.append(
            "phi_J not yet determined for alpha = " + ", ".join(f"{a:g}" for a in assumed)
            + f": runs at phi_J placed at phi = {estimated_phi_J(assumed[0]):g} (middle "
            "of phi_scan); a run's cost does not depend on phi in the model, only "
            "runs shared with the scan may be counted twice")
    assumptions.append("cost = (warmup + production strain) / (gammadot dt) steps "
                       "x N / speed(alpha, integrator); preparation and sampling not "
                       "counted")
    table = cost_model.estimate(plan, SPEED)
    return cost_model.format_estimate(table, SCALE, SPEED, assumptions)
