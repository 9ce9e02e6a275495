# The configuration: checked against workflow/schemas/config.schema.yaml, the
# scale chosen (config scale) and its rate lists checked against each other.
# Every other file reads the scale's settings as S.
#
# The figures' design facts (figures/spec.py, plain Python: no matplotlib) are
# imported from the repository, even where Snakemake's interpreter did not
# install the package.

import math
import os
import sys

from snakemake.utils import validate

sys.path.insert(0, workflow.basedir)
from figures import spec as figure_spec  # noqa: E402
from plan import scale as plan_scale  # noqa: E402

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
#: The scale as the run plan reads it (plan/scale.py).
SCALE_PLAN = plan_scale.Scale.from_settings(SCALE, S)
for problem in SCALE_PLAN.problems():
    _config_error(problem)
#: The swept aspect ratios (fig 2, 3, 4, 7, 9b, 10): every scale runs them.
SWEPT_ALPHAS = figure_spec.SWEPT_ALPHAS
for needed in SWEPT_ALPHAS:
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


configured_phi_J = SCALE_PLAN.configured_phi_J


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


_check_rates()


def _check_names():
    """Every configured value that names a run has an exact name
    (plan.naming): it is run as configured, or refused here."""
    from plan import naming

    named = [("alphas", naming.alpha_text, S["alphas"] + S.get("alphas_wz", [])),
             ("phis", naming.phi_text, S["phis"] + S["phi_scan"] + list(S["phi_J"].values())),
             ("gammadots", naming.rate_text, RATES),
             ("mu_capped", naming.mu_text, [S["mu_capped"]])]
    for key, text, values in named:
        for value in values:
            try:
                text(value)
            except naming.NamingError as error:
                _config_error(f"scales.{SCALE}.{key}: {error}")


_check_names()


def _uses_conda():
    try:
        from snakemake.settings.types import DeploymentMethod

        return DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method
    except (ImportError, AttributeError):
        return False


# Every step runs the project's code: with --use-conda the environment's
# python, else the interpreter that runs Snakemake (which has it installed).
# The rules name it as $SHEARJAM_PYTHON, an environment variable of their
# shell, not in their text or params: how Snakemake was started
# (.venv/bin/snakemake or python -m snakemake) reruns nothing. A cluster job
# sets it again, as it reads this file too.
os.environ["SHEARJAM_PYTHON"] = "python" if _uses_conda() else sys.executable


envvars:
    "SHEARJAM_PYTHON",
