# Runs whose strains are decided by accuracy (docs/stopping.md, "In the
# workflow"): a scale's `accuracy` block gives the runs at N and those at
# N_large (fig 11c) target errors between strain bounds, and may end the
# warm-up at the steady state (--warmup auto). What each run is expected to
# need, from the measured error per strain (workflow/error_per_strain.yaml),
# is what the estimate counts (planned_strains, the one place that decides
# it); the most the rules let it take is what a cluster job asks for and
# what its segments cut (longest_strains).

import os

from analysis import accuracy as accuracy_model
from plan import strains as plan_strains

ERROR_PER_STRAIN_FILE = config["error_per_strain"]
ACCURACY = plan_strains.accuracy_block(SCALE_PLAN)


def _load_errors():
    path = (ERROR_PER_STRAIN_FILE if os.path.isabs(ERROR_PER_STRAIN_FILE)
            else os.path.join(workflow.basedir, ERROR_PER_STRAIN_FILE))
    try:
        return accuracy_model.load_error_model(path)
    except ValueError as error:
        _config_error(str(error))


def _targets(spec):
    """The targets of a run class's spec, as timeseries.stopping.Target."""
    return [accuracy_model.parse_target(f"{name}={value}")
            for name, value in spec["targets"].items()]


def _check_accuracy():
    """Refuse, with one line, a target that does not parse, a bound that is
    crossed, or an observable without a measured error per strain."""
    for scale, settings in config["scales"].items():
        block = settings.get("accuracy") or {}
        for run_class, spec in (block.get("production") or {}).items():
            where = f"scales.{scale}.accuracy.production.{run_class}"
            try:
                targets = _targets(spec)
                for target in targets:
                    ERRORS.entry(target.name)
            except ValueError as error:
                _config_error(f"{where}.targets: {str(error).split(': ', 1)[-1]}")
            if run_class == "N_large" and int(settings["N_large"]) == int(settings["N"]):
                _config_error(f"{where}: N_large equals N, so every run is of class N "
                              f"(give the targets under production.N)")
            if spec["min_strain"] > spec["max_strain"]:
                _config_error(f"{where}: min_strain {spec['min_strain']:g} exceeds "
                              f"max_strain {spec['max_strain']:g}")
        warmup = block.get("warmup")
        if warmup and warmup["min_strain"] > min(warmup["max_strain"],
                                                 warmup.get("max_strain_chained",
                                                            warmup["max_strain"])):
            _config_error(f"scales.{scale}.accuracy.warmup: min_strain exceeds a max_strain")


ERRORS = _load_errors()
_check_accuracy()


def expected_production(spec, scene, check_every):
    """The production strain a run with targets is expected to need
    (analysis.accuracy.ErrorModel, from the measured error per strain)."""
    return ERRORS.expected_strain(_targets(spec), int(scene.N), float(scene.gammadot),
                                  spec["min_strain"], spec["max_strain"], check_every)


def planned_strains(wildcards):
    """``(warmup, production, by_accuracy)`` of a grid run as planned
    (plan.strains.planned_strains)."""
    return plan_strains.planned_strains(SCALE_PLAN, wildcards_scene(wildcards),
                                        expected_production)


def run_production(wildcards):
    """The production strain of a run (plan.runs.production_strain): the
    scale's, or a replica's share of its ensemble's; written exactly."""
    # Undivided, the value as configured: a finished run keeps its params.
    if not SCALE_PLAN.ensemble_production:
        return S["production_strain"]
    return naming.general(plan_runs.production_strain(SCALE_PLAN, wildcards_scene(wildcards)))


def longest_strains(wildcards):
    """``(warmup, production)``: the most a grid run may discard and produce
    (plan.strains.longest_strains). The engine cuts this longest run into
    segments (--stop-at-fraction), so the segment count and a job's runtime
    come from it (cluster.smk); a run that its rules end sooner leaves the
    later segments only its state to pass on."""
    return plan_strains.longest_strains(SCALE_PLAN, wildcards_scene(wildcards),
                                        expected_production)


def accuracy_options(wildcards):
    """The engine options of a run whose strains accuracy decides
    (planned_strains), else "" (numbers written exactly, plan.naming)."""
    if not planned_strains(wildcards)[2]:
        return ""
    options = []
    warmup = ACCURACY.get("warmup")
    scene = wildcards_scene(wildcards)
    if warmup:
        most = plan_strains.auto_warmup_max(SCALE_PLAN, scene)
        options += ["--warmup auto", f"--warmup-min-strain {naming.general(warmup['min_strain'])}",
                    f"--warmup-max-strain {naming.general(most)}",
                    f"--warmup-observables {','.join(warmup['observables'])}"]
    spec = plan_strains.production_spec(SCALE_PLAN, scene)
    if spec is not None:
        options += [f"--target {name}={value}" for name, value in spec["targets"].items()]
        options += [f"--min-strain {naming.general(spec['min_strain'])}",
                    f"--max-strain {naming.general(spec['max_strain'])}"]
    options.append(f"--check-every {naming.general(plan_strains.check_every(SCALE_PLAN))}")
    return " ".join(options)


def accuracy_assumptions():
    """What the estimate assumes of the runs' strains (printed)."""
    warmup = ACCURACY.get("warmup")
    fixed = (f"warm-up fixed: {S['warmup_strain']:g} from a fresh start, "
             f"{S.get('warmup_strain_chained', S['warmup_strain']):g} from the next higher "
             "rate's steady state")
    if not ACCURACY:
        return [fixed]
    lines = [] if warmup else [f"{fixed} (docs/stopping.md, \"The warm-up\")"]
    if warmup:
        lines.append(
            f"auto warm-up expected to discard its maximum ({warmup['max_strain']:g} fresh, "
            f"{warmup.get('max_strain_chained', warmup['max_strain']):g} chained): no "
            "measured run was steady sooner (docs/stopping.md)")
    source = ERRORS.source
    production = ACCURACY.get("production") or {}
    lines.extend(f"runs at {run_class}: fixed production strain "
                 f"{S['production_strain']:g} (no targets)"
                 for run_class in ("N", "N_large") if run_class not in production
                 and (run_class == "N" or int(S["N_large"]) != int(S["N"])))
    for run_class, spec in production.items():
        targets = _targets(spec)
        parts = []
        for target in targets:
            e = ERRORS.entry(target.name)
            kind = "relative" if target.relative is not None else "absolute"
            parts.append(
                f"{target.name}: sigma_1 = {e['sigma_1_relative' if kind == 'relative' else 'sigma_1']:.3g}"
                f" ({kind}) at N = {ERRORS.reference_N} x (N/{ERRORS.reference_N})^-"
                f"{e['N_exponent']:.3g}, error reliable from the measured median strain at the "
                "nearest measured rate")
        lines.append(
            f"runs at {run_class}: production = clamp(max((sigma_1(N)/target)^2, reliable "
            f"strain), {spec['min_strain']:g}, {spec['max_strain']:g}) rounded up to whole "
            f"checks; " + "; ".join(parts))
    lines.append(f"errors per strain from {ERROR_PER_STRAIN_FILE} ({source.get('run_files')} "
                 f"run files; {source.get('command', '?').split(' --out')[0]})")
    lines.append("CPU time counts the expected strains; a cluster job asks for the "
                 "longest run the rules allow (warm-up maximum + max_strain), split "
                 "into segments where that exceeds slurm_max_runtime")
    return lines
