# Configuration, run paths and the runs each figure needs.
#
# A run is one scene: (alpha, phi, gammadot, mu, N) plus the scale's integrator
# settings. Its path is canonical and stable: numbers are always formatted the
# same way (alpha "1.02", phi "0.652", gammadot "1e-04", mu "inf" or "0.1").

import json
import math
import os
import sys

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

SCALE = config["scale"]
if SCALE not in config["scales"]:
    _config_error(f"scale '{SCALE}' is not one of {sorted(config['scales'])}")
S = config["scales"][SCALE]
for needed in (1.0, 1.02):
    if needed not in S["alphas"]:
        _config_error(f"scales.{SCALE}.alphas must contain {needed}")

RATES = sorted(S["gammadots"])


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
FIGURES = ["fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10",
           "fig11"]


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
    """The scale's shear rate nearest ``target`` on a log scale."""
    return min(RATES, key=lambda g: abs(math.log(g / target)))


def spanning_rates():
    """Lowest, middle and highest rate: the scale's stand-in for fig 2's
    1e-8, 1e-6, 1e-4."""
    return sorted({RATES[0], RATES[len(RATES) // 2], RATES[-1]})


def configured_phi_J(alpha):
    for key, value in S["phi_J"].items():
        if abs(float(key) - float(alpha)) < 1e-9:
            return value
    return None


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
    reference exponent q of MODEL.md Section 6)."""
    if configured_phi_J(alpha) is not None:
        return []
    scan = [run_path(alpha, phi, g) for phi in S["phi_scan"] for g in RATES]
    reference = configured_phi_J(1.0)
    sphere_phis = set(S["phis"]) | ({reference} if reference is not None
                                     else set(S["phi_scan"]))
    reference_runs = [run_path(1.0, phi, g) for phi in sorted(sphere_phis) for g in RATES]
    return scan + reference_runs


def runs_for(figure):
    """Run files a figure needs (FIGURES.md), within this scale's grid."""
    a_sphere, a_ellipsoid = 1.0, 1.02
    by_phi = lambda alphas, phis, rates, mu=math.inf: [
        run_path(a, p, g, mu) for a in alphas for p in phis for g in rates]
    at_phi_J = lambda alphas, N=None: [
        run_path(a, phi_J_of(a), g, N=N) for a in alphas for g in RATES]
    reference = nearest_rate(1e-5)
    if figure == "fig2":
        return by_phi([a_sphere, a_ellipsoid], S["phis"], spanning_rates())
    if figure == "fig3":
        return (by_phi([a_sphere, a_ellipsoid], S["phis"], RATES)
                + at_phi_J([a_ellipsoid]))
    if figure == "fig4":
        dense = [p for p in S["phis"] if p >= 0.60]
        return by_phi([a_sphere], dense, [reference]) + by_phi([a_ellipsoid], dense, RATES)
    if figure in ("fig5", "fig6"):
        return at_phi_J(S["alphas"])
    if figure == "fig7":
        dense = [p for p in S["phis"] if p >= 0.58]
        return (by_phi([a_ellipsoid], dense, RATES)
                + by_phi([a_ellipsoid], dense, RATES, S["mu_capped"]))
    if figure == "fig8":
        return at_phi_J([a_sphere, a_ellipsoid])
    if figure == "fig9":
        return at_phi_J([a_sphere, a_ellipsoid]) + by_phi([a_sphere, a_ellipsoid],
                                                          [0.648], RATES)
    if figure == "fig10":
        loose = [p for p in S["phis"] if p >= 0.50]
        return by_phi([a_sphere], loose, [reference]) + by_phi([a_ellipsoid], loose, RATES)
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
        figure, [1.0, 1.02])
    return [phi_J_path(a) for a in alphas]


def init_from(wildcards):
    """The steady state at the next higher rate, if chaining is on."""
    if not S["chain_init"]:
        return []
    rate = float(wildcards.gammadot)
    higher = [g for g in RATES if g > rate * (1 + 1e-9)]
    if not higher:
        return []
    return [RUN_PATH.format(scale=wildcards.scale, alpha=wildcards.alpha,
                            phi=wildcards.phi, gammadot=fmt_rate(higher[0]),
                            mu=wildcards.mu, N=wildcards.N)]


# Measured engine speed (particle-steps per second, one thread, heun) used for
# run-time estimates; refined by the cost study.
SPEED_SPHERES = 2.0e6
SPEED_SPHEROIDS = 5.0e5


def expected_minutes(wildcards):
    steps = (S["warmup_strain"] + S["production_strain"]) / (
        float(wildcards.gammadot) * S["dt"])
    speed = SPEED_SPHERES if float(wildcards.alpha) == 1.0 else SPEED_SPHEROIDS
    return max(1, math.ceil(1.5 * steps * int(wildcards.N) / speed / 60 + 1))


#: Runs expected to take at most this many minutes share one cluster
#: submission (the Slurm profile bundles them with --group-components).
SHORT_RUN_MINUTES = 10


def short_run_group(wildcards):
    """Cluster group of a run: short runs are batched, long ones go alone.
    Ignored when running locally."""
    return "short_runs" if expected_minutes(wildcards) <= SHORT_RUN_MINUTES else None
