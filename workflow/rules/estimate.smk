# Plans: what a target runs, without running anything (the `estimate`
# target, cost.smk): every figure's runs (plan/runs.py) with their settings
# and the rate chain below them, the cost study's runs, the expected CPU
# hours, and the wall time the dependencies between runs impose
# (plan/schedule.py: the critical path and the make-span on a cluster).

import dataclasses
import functools
import math
import os

from analysis import cost as cost_model

#: Cluster sizes (cores) the estimate gives the make-span for.
ESTIMATE_CORES = (32, 256, 1024, 4096)


def run_settings(scene, scale=None):
    """The settings of a grid run as planned (for the estimate), by the
    scale's plan (``scale``, default this scale's)."""
    scale = scale or SCALE_PLAN
    warmup, strain, by_accuracy = plan_strains.planned_strains(scale, scene,
                                                               expected_production)
    one_thread = SPEED.run_seconds(scene.alpha, scene.N, scene.gammadot, S["dt"],
                                   S["integrator"], warmup, strain)
    threads = plan_schedule.threads_for(
        one_thread, lambda n: SPEED.speedup(scene.alpha, S["integrator"], n),
        scale.most_threads, 3600 * scale.threads_from_hours)
    return {"path": scene_path(scene), "scene": scene, "alpha": scene.alpha,
            "phi": scene.phi, "gammadot": scene.gammadot, "mu": scene.mu, "N": int(scene.N),
            "dt": S["dt"], "integrator": S["integrator"], "warmup_strain": warmup,
            "strain": strain, "accuracy": by_accuracy, "threads": threads}


@functools.cache
def undetermined_alphas():
    """Aspect ratios whose phi_J is neither configured nor yet determined."""
    return [a for a in plan_runs.scanned_alphas(SCALE_PLAN)
            if not os.path.isfile(phi_J_path(a))]


@functools.cache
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


def figure_plan(figure, scenes=None, scale=None):
    """Every run a figure's target makes: its own (``scenes``, default the
    figure's), the phi_J scans behind the phi_J files it reads, and the rate
    chain below them, by the scale's plan (``scale``, default this scale's)."""
    scale = scale or SCALE_PLAN
    scans = [s for alpha in plan_runs.phi_J_alphas(scale, figure)
             for s in plan_runs.phi_J_scan_scenes(scale, alpha)]
    if scenes is None:
        scenes = plan_runs.figure_scenes(scale, figure, estimated_phi_J)
    return [run_settings(s, scale) for s in plan_runs.with_chains(scale, [*scenes, *scans])]


def waits_for(scene, scale=None):
    """The runs that must finish before ``scene`` starts: the run it starts
    from, and, at a phi_J still to be determined, the scan that determines it."""
    scale = scale or SCALE_PLAN
    parent = plan_runs.chain_parent(scale, scene)
    if parent is not None:
        return [parent]
    # The top of a ladder at a phi_J to be determined waits for the scan; the
    # ladder's lower runs wait for it through their chain, and the scan's
    # runs at its lowest rate for the rest of the scan through theirs.
    if (scene.alpha in undetermined_alphas()
            and math.isclose(scene.phi, estimated_phi_J(scene.alpha), abs_tol=1e-9)):
        scan = plan_runs.phi_J_scan_scenes(scale, scene.alpha)
        if not scale.chain_init:
            return scan
        lowest = min(s.gammadot for s in scan)
        return [s for s in scan if s.gammadot == lowest]
    return []


def run_hours(run):
    """Expected wall hours of a planned run on its threads."""
    return SPEED.run_seconds(run["alpha"], run["N"], run["gammadot"], run["dt"],
                             run["integrator"], run["warmup_strain"], run["strain"],
                             run["threads"]) / 3600


def critical_path(runs, scale=None):
    """The critical path of ``runs`` (plan.schedule), each on its threads."""
    scale = scale or SCALE_PLAN
    hours = {run["scene"]: run_hours(run) for run in runs}
    return plan_schedule.critical_path(
        list(hours), lambda scene: waits_for(scene, scale),
        lambda scene: 3600 * hours.get(scene) if scene in hours else
        3600 * run_hours(run_settings(scene, scale)))


def replicas_choice_text():
    """With wall_time_target_days: the fewest replicas a scene (each with
    its share of the production, ensemble_production) whose plan finishes
    within the target, separately for the runs at N and at N_large, with
    the CPU hours and critical path of every count tried (text; "" without
    a target). Nothing is changed: a scale adopts the choice in config.yaml."""
    target = SCALE_PLAN.wall_time_target_days
    if math.isinf(target):
        return ""
    lines = [f"Replicas for a critical path of at most {target:g} days "
             "(wall_time_target_days; each of K replicas produces production_strain / K, "
             "ensemble_production, and keeps its own warm-up):"]
    for label, roles, large in (("runs at N", plan_scale.N_ROLES, False),
                                ("runs at N_large (fig 11c)", ("wz",), True)):
        if large and SCALE_PLAN.N_large == SCALE_PLAN.N:
            continue

        def evaluate(count, large=large):
            # K replicas of a scene are K independent copies of one run with
            # production_strain / K: the plan of one replica with that share
            # has the ensemble's critical path and 1/K of its CPU time.
            scale = dataclasses.replace(
                SCALE_PLAN, replicas=dict.fromkeys(plan_scale.ROLES, 1),
                production_strain=SCALE_PLAN.production_strain / count)
            every = plan_runs.with_chains(scale, plan_runs.all_scenes(scale, estimated_phi_J))
            runs = [run_settings(s, scale) for s in every
                    if (plan_runs.run_class(scale, s) == "N_large") == large]
            core = count * sum(run["threads"] * 3600 * run_hours(run) for run in runs)
            return core, critical_path(runs, scale).seconds

        chosen, tried = plan_schedule.least_replicas(evaluate, target * plan_schedule.DAY)
        lines.append(f"  {label}:")
        for count, core, critical in tried:
            lines.append(f"    K = {count:>2}: {core / 3600:.4g} CPU hours, critical path "
                         f"{critical / plan_schedule.DAY:.3g} days")
        if chosen is None:
            lines.append(f"    no K up to {tried[-1][0]} meets {target:g} days (the "
                         "warm-ups on the path alone are longer)")
        else:
            keys = ", ".join(f"{role}: {chosen}" for role in roles)
            lines.append(f"    chosen: K = {chosen} (config.yaml: replicas: {{{keys}}}, "
                         "ensemble_production: true)")
    return "\n".join(lines)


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
    parts = [cost_model.format_estimate(table, SCALE, SPEED, assumptions, critical),
             cost_model.format_breakdown(list(grid.values()), SPEED, "N"),
             wall_time_text(list(grid.values())), replicas_choice_text()]
    return "\n\n".join(part for part in parts if part)
