# Plans: what a target runs, without running anything (the `estimate`
# target, cost.smk): every figure's runs (plan/runs.py) with their settings
# and the rate chain below them, the cost study's runs, the expected CPU
# hours, and the wall time the dependencies between runs impose
# (plan/schedule.py: the critical path and the make-span on a cluster).

import math
import os

from analysis import cost as cost_model

#: Cluster sizes (cores) the estimate gives the make-span for.
ESTIMATE_CORES = (32, 256, 1024, 4096)


def run_settings(scene):
    """The settings of a grid run as planned (for the estimate)."""
    warmup, strain, by_accuracy = plan_strains.planned_strains(SCALE_PLAN, scene,
                                                               expected_production)
    one_thread = SPEED.run_seconds(scene.alpha, scene.N, scene.gammadot, S["dt"],
                                   S["integrator"], warmup, strain)
    threads = plan_schedule.threads_for(
        one_thread, lambda n: SPEED.speedup(scene.alpha, S["integrator"], n),
        SCALE_PLAN.most_threads, 3600 * SCALE_PLAN.threads_from_hours)
    return {"path": scene_path(scene), "scene": scene, "alpha": scene.alpha,
            "phi": scene.phi, "gammadot": scene.gammadot, "mu": scene.mu, "N": int(scene.N),
            "dt": S["dt"], "integrator": S["integrator"], "warmup_strain": warmup,
            "strain": strain, "accuracy": by_accuracy, "threads": threads}


def undetermined_alphas():
    """Aspect ratios whose phi_J is neither configured nor yet determined."""
    return [a for a in plan_runs.scanned_alphas(SCALE_PLAN)
            if not os.path.isfile(phi_J_path(a))]


def estimated_phi_J(alpha):
    """phi_J(alpha) without running anything: configured, or already
    determined (its file exists), or else a stand-in halfway between the two
    middle densities of the scan: a determined phi_J (rounded to 0.001) is
    rarely a scan density, so its ladder is counted as runs of its own, which
    wait for the scan (a run's cost does not depend on phi in the model)."""
    value = configured_phi_J(alpha)
    if value is None and os.path.isfile(phi_J_path(alpha)):
        import xarray as xr

        with xr.open_dataset(phi_J_path(alpha), engine="netcdf4") as ds:
            value = float(ds["phi_J_used"].values.reshape(-1)[0])
    if value is None:
        scan = sorted(S["phi_scan"])
        middle = len(scan) // 2
        value = round((scan[middle - 1] + scan[middle]) / 2 if len(scan) > 1 else scan[0] + 0.005,
                      3)
    return value


def figure_plan(figure, scenes=None):
    """Every run a figure's target makes: its own (``scenes``, default the
    figure's), the phi_J scans behind the phi_J files it reads, and the rate
    chain below them."""
    scans = [s for alpha in plan_runs.phi_J_alphas(SCALE_PLAN, figure)
             for s in plan_runs.phi_J_scan_scenes(SCALE_PLAN, alpha)]
    if scenes is None:
        scenes = plan_runs.figure_scenes(SCALE_PLAN, figure, estimated_phi_J)
    return [run_settings(s) for s in plan_runs.with_chains(SCALE_PLAN, scenes + scans)]


def waits_for(scene):
    """The runs that must finish before ``scene`` starts: the run it starts
    from, and, at a phi_J still to be determined, the scan that determines it."""
    before = [p for p in [plan_runs.chain_parent(SCALE_PLAN, scene)] if p is not None]
    if (scene.alpha in undetermined_alphas()
            and math.isclose(scene.phi, estimated_phi_J(scene.alpha), abs_tol=1e-9)):
        before += plan_runs.phi_J_scan_scenes(SCALE_PLAN, scene.alpha)
    return before


def run_hours(run):
    """Expected wall hours of a planned run on its threads."""
    return SPEED.run_seconds(run["alpha"], run["N"], run["gammadot"], run["dt"],
                             run["integrator"], run["warmup_strain"], run["strain"],
                             run["threads"]) / 3600


def critical_path(runs):
    """The critical path of ``runs`` (plan.schedule), each on its threads."""
    hours = {run["scene"]: run_hours(run) for run in runs}
    return plan_schedule.critical_path(
        list(hours), waits_for,
        lambda scene: 3600 * hours.get(scene) if scene in hours else
        3600 * run_hours(run_settings(scene)))


def wall_time_text(grid):
    """The critical path of the whole scale, its runs, and the make-span
    bounds on a few cluster sizes (text)."""
    path = critical_path(grid)
    core_hours = sum(run["threads"] * run_hours(run) for run in grid)
    policy = (f"runs over {SCALE_PLAN.threads_from_hours:g} hours on one thread on up to "
              f"{SCALE_PLAN.most_threads} threads, by their measured speed-up"
              if SCALE_PLAN.most_threads > 1 else "one thread a run")
    lines = [f"Wall time ({policy}; queue waits not counted): critical path "
             f"{path.seconds / 3600:.4g} hours = {path.days:.3g} days, {len(path.runs)} runs "
             "one after another:"]
    for scene in path.runs:
        run = run_settings(scene)
        hours = run_hours(run)
        jobs = segments_for(3600 * hours)
        lines.append(f"    {scene_path(scene)}  {hours:.4g} h on {run['threads']} "
                     f"thread{'s' * (run['threads'] > 1)} in {jobs} job{'s' * (jobs > 1)}")
    lines.append("Make-span on P cores (no schedule is faster than the first, a greedy "
                 "one is no slower than the second):")
    for cores in ESTIMATE_CORES:
        low, high = plan_schedule.makespan_bounds(core_hours * 3600, path.seconds, cores)
        lines.append(f"    P = {cores:>5}: {low / plan_schedule.DAY:.3g} to "
                     f"{high / plan_schedule.DAY:.3g} days")
    return "\n".join(lines)


def estimate_text():
    """Expected CPU hours and critical path of every figure, the study and
    the whole scale."""
    plan = {figure: figure_plan(figure) for figure in FIGURES}
    plan["headline"] = figure_plan(
        "fig8", plan_runs.headline_scenes(SCALE_PLAN, estimated_phi_J))
    critical = {figure: critical_path(runs).days for figure, runs in plan.items()}
    reference = {"paths": cost_paths(cost_settings()), "settings": cost_settings()}
    plan["cost"] = [run for p in cost_plan() + [reference] for run in cost_run_settings(p)]
    assumed = undetermined_alphas()
    assumptions = []
    if assumed:
        assumptions.append(
            "phi_J not yet determined for alpha = " + ", ".join(f"{a:g}" for a in assumed)
            + f": runs at phi_J placed at phi = {estimated_phi_J(assumed[0]):g} (between "
            "the middle densities of phi_scan), started once the scan has finished; a "
            "run's cost does not depend on phi in the model")
    assumptions.extend(accuracy_assumptions())
    assumptions.append("cost = (warmup + production strain) / (gammadot dt) steps "
                       "x N / speed(alpha, integrator, N); preparation and sampling not "
                       "counted")
    grid = {run["path"]: run for figure in FIGURES for run in plan[figure]}
    critical["total"] = critical_path(list(grid.values())).days
    table = cost_model.estimate(plan, SPEED)
    return (cost_model.format_estimate(table, SCALE, SPEED, assumptions, critical) + "\n\n"
            + cost_model.format_breakdown(list(grid.values()), SPEED, "N") + "\n\n"
            + wall_time_text(list(grid.values())))
