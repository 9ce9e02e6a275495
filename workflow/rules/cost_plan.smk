# The cost-accuracy study's plan (rules in cost.smk): its reference scene, the
# runs that each vary one setting, their paths and their runtimes. Every
# systematic setting and the reference run as `cost.replicas` independent
# replicas (seeds cost.seed, cost.seed + 1, ...; the seed is a level of the
# path); the strain series runs once, at the first seed.


C = S["cost"]
COST_REF = C["reference"]
#: The cost scene's density: cost.phi, else the configured phi_J(alpha) (a
#: density fixed before anything runs, so the cost study waits for no scan).
COST_PHI = C.get("phi", configured_phi_J(C["alpha"]))
if COST_PHI is None:
    _config_error(f"scales.{SCALE}.cost.alpha = {C['alpha']} needs a density: "
                  f"cost.phi or a configured phi_J (scales.{SCALE}.phi_J)")
COST_SCENE = ("{integrator}/dt~{dt}/tolerance~{tolerance}/strain~{strain}/"
              "alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/mu~{mu}/N~{N}/seed~{seed}")
#: Independent replicas of each systematic setting and of the reference.
COST_REPLICAS = int(C.get("replicas", 1))
#: The first replica's seed (the scale's seed unless cost.seed says).
COST_SEED = int(C.get("seed", S["seed"]))
COST_RUN_PATH = f"results/{{scale}}/cost/runs/{COST_SCENE}.nc"
COST_LOG_PATH = f"results/{{scale}}/logs/cost/{COST_SCENE}.log"
COST_BENCHMARK_PATH = f"results/{{scale}}/benchmarks/cost/{COST_SCENE}.tsv"
#: A study run: the grid's command line; a run the engine stops as unstable
#: (exit 3) leaves a marker file instead of failing.
COST_ENGINE_RUN = f"{ENGINE_RUN}{RECORD_UNSTABLE}"


wildcard_constraints:
    integrator=r"heun|verlet",
    dt=naming.NUMBER_PATTERN,
    tolerance=naming.RATE_PATTERN,
    strain=naming.NUMBER_PATTERN,
    seed=r"[0-9]+",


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


def cost_path(settings, seed=COST_SEED):
    return COST_RUN_PATH.format(seed=int(seed),
        scale=SCALE, integrator=settings["integrator"], dt=naming.general(settings["dt"]),
        tolerance=naming.scientific(settings["contact_tolerance"]),
        strain=naming.general(settings["strain"]), alpha=fmt_alpha(C["alpha"]),
        phi=fmt_phi(COST_PHI), gammadot=fmt_rate(C["gammadot"]), mu="inf",
        N=settings["N"])


def cost_paths(settings, replicas=COST_REPLICAS):
    """The run files of a setting's replicas (seeds COST_SEED, COST_SEED + 1, ...)."""
    return [cost_path(settings, COST_SEED + k) for k in range(replicas)]


def cost_plan():
    """Every point of the study: series, value, run paths (the replicas;
    one for the strain series), settings."""
    vary = C["vary"]
    points = [(f"dt-{integrator}", dt) for integrator in ("heun", "verlet")
              for dt in vary["dt"]]
    points += [("tolerance", tol) for tol in vary["contact_tolerance"]]
    points += [("strain", strain) for strain in vary["strain"]]
    points += [("N", N) for N in vary["N"]]
    plan = []
    for series, value in points:
        settings = cost_settings(series, value)
        paths = cost_paths(settings, 1 if series == "strain" else COST_REPLICAS)
        plan.append({"series": series, "value": f"{value:g}", "paths": paths,
                     "settings": settings})
    return plan


def cost_runs():
    return unique(cost_paths(cost_settings())
                  + [path for p in cost_plan() for path in p["paths"]])


def cost_run_settings(entry):
    """The runs of a plan entry (its replicas) in the estimate's terms."""
    s = entry["settings"]
    return [{"path": path, "alpha": C["alpha"], "N": s["N"],
             "gammadot": C["gammadot"], "dt": s["dt"], "integrator": s["integrator"],
             "warmup_strain": C["warmup_strain"], "strain": s["strain"]}
            for path in entry["paths"]]


def cost_expected_minutes(wildcards):
    """A study run is one job (not split into segments): one that needs more
    than SLURM_MAX_RUNTIME goes on through the retries (--max-wall-time, exit
    75, resume)."""
    return job_minutes(SPEED.run_seconds(
        float(wildcards.alpha), int(wildcards.N), float(wildcards.gammadot),
        float(wildcards.dt), wildcards.integrator, C["warmup_strain"],
        float(wildcards.strain)))
