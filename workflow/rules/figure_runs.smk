# The figure-to-runs map as paths: the run plan (plan/runs.py: the scenes each
# figure needs, their replicas, the rate chain below them) turned into the
# files of this scale, and the phi_J determinations behind them.

FIGURES = list(figure_spec.FIGURES)


def phi_J_of(alpha):
    """phi_J(alpha) as the runs use it: configured (as configured, to the
    last digit), or read from the determination (a checkpoint, so the DAG is
    re-evaluated once known), there rounded to the run grid (0.001)."""
    value = configured_phi_J(alpha)
    if value is not None:
        return value
    import xarray as xr

    path = checkpoints.phi_J.get(scale=SCALE, alpha=fmt_alpha(alpha)).output[0]
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return float(ds["phi_J_used"].values.reshape(-1)[0])


def unique(paths):
    return sorted(set(paths))


def phi_J_runs(alpha):
    """Run files that determine phi_J(alpha) (none if configured)."""
    return [scene_path(s) for s in plan_runs.phi_J_scan_scenes(SCALE_PLAN, alpha)]


def runs_for(figure, phi_J=phi_J_of):
    """Run files a figure needs (docs/figures.md), within this scale's grid.
    ``phi_J``: the function giving phi_J(alpha) on the run grid (the estimate
    passes one that needs no simulation)."""
    return [scene_path(s) for s in plan_runs.figure_scenes(SCALE_PLAN, figure, phi_J)]


def all_runs():
    """Every run of the scale: the figures' and the phi_J scans'."""
    return [scene_path(s) for s in plan_runs.all_scenes(SCALE_PLAN, phi_J_of)]


def phi_J_inputs(figure):
    """The phi_J files a figure's dataset records (all alphas it shows)."""
    return [phi_J_path(a) for a in plan_runs.phi_J_alphas(SCALE_PLAN, figure)]


def init_from(wildcards):
    """The steady state the run starts from: the same replica at the next
    higher rate of its scene's rates, if chaining is on (plan.runs.chain_parent)."""
    parent = plan_runs.chain_parent(SCALE_PLAN, wildcards_scene(wildcards))
    return [scene_path(parent, wildcards.scale)] if parent is not None else []


def run_warmup(wildcards):
    """The discarded warm-up strain of a grid run (plan.runs.warmup_strain)."""
    return plan_runs.warmup_strain(SCALE_PLAN, wildcards_scene(wildcards))


def run_seed(wildcards):
    """The seed of a grid run: the scale's seed plus its replica index."""
    return plan_runs.seed_of(SCALE_PLAN, wildcards_scene(wildcards))
