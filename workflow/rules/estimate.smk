# Plans: what a target runs, without running anything (the `estimate`
# target, cost.smk): every figure's runs with their settings and the rate
# chain below them, the cost study's runs, and the expected CPU hours.

import os

from analysis import cost as cost_model


def run_settings(path):
    """The settings of a grid run from its canonical path (for the estimate)."""
    w = run_wildcards(path)
    warmup, strain, by_accuracy = planned_strains(w)
    return {"path": path, "alpha": float(w.alpha), "phi": float(w.phi),
            "gammadot": float(w.gammadot), "mu": float(w.mu), "N": int(w.N),
            "dt": S["dt"], "integrator": S["integrator"],
            "warmup_strain": warmup, "strain": strain, "accuracy": by_accuracy}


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
    return value


def figure_plan(figure):
    """Every run a figure's target makes: its own, the phi_J scans behind
    the phi_J files it reads, and the rate chain below them."""
    alphas = {float(os.path.basename(p)[len("alpha~"):-len(".nc")])
              for p in phi_J_inputs(figure)}
    scans = [path for alpha in sorted(alphas) for path in phi_J_runs(alpha)]
    paths = with_init_chain(runs_for(figure, phi_J=estimated_phi_J) + scans)
    return [run_settings(path) for path in paths]


def estimate_text():
    """Expected CPU hours of every figure, the study and the whole scale."""
    plan = {figure: figure_plan(figure) for figure in FIGURES}
    reference = {"paths": cost_paths(cost_settings()), "settings": cost_settings()}
    plan["cost"] = [run for p in cost_plan() + [reference] for run in cost_run_settings(p)]
    assumed = [a for a in sorted(set(S["alphas"]) | set(S["alphas_wz"]))
               if configured_phi_J(a) is None and not os.path.isfile(phi_J_path(a))]
    assumptions = []
    if assumed:
        assumptions.append(
            "phi_J not yet determined for alpha = " + ", ".join(f"{a:g}" for a in assumed)
            + f": runs at phi_J placed at phi = {estimated_phi_J(assumed[0]):g} (middle "
            "of phi_scan); a run's cost does not depend on phi in the model, only "
            "runs shared with the scan may be counted twice")
    assumptions.extend(accuracy_assumptions())
    assumptions.append("cost = (warmup + production strain) / (gammadot dt) steps "
                       "x N / speed(alpha, integrator, N); preparation and sampling not "
                       "counted")
    table = cost_model.estimate(plan, SPEED)
    grid = {run["path"]: run for figure in FIGURES for run in plan[figure]}
    return (cost_model.format_estimate(table, SCALE, SPEED, assumptions) + "\n\n"
            + cost_model.format_breakdown(list(grid.values()), SPEED, "N"))
