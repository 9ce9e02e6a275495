"""What a run discards and produces, as planned (docs/stopping.md, "In the
workflow").

Fixed strains are the scale's warm-up (``plan.runs.warmup_strain``) and
its production (``plan.runs.production_strain``: a replica's share of the
ensemble's with ``ensemble_production``). A scale's ``accuracy`` block lets the runs of a class
(``N`` or ``N_large``, ``plan.runs.run_class``) stop at target errors between
strain bounds, and may end the warm-up at the steady state (``--warmup
auto``). What such a run is expected to need comes from the measured error
per strain; the caller passes it as ``expected_strain(spec, scene,
check_every)`` (the workflow: ``analysis.accuracy.ErrorModel``), so this
module stays plain Python.

Tests: tests/test_plan.py.
"""
from . import runs


def accuracy_block(scale):
    """The scale's ``accuracy`` settings ({} when its strains are fixed)."""
    return scale.settings.get("accuracy") or {}


def check_every(scale):
    """Strain between a run's checks of its errors."""
    return accuracy_block(scale).get("check_every", 0.1)


def production_spec(scale, scene):
    """The targets and bounds for this run's class, or None (fixed
    production_strain)."""
    return (accuracy_block(scale).get("production") or {}).get(runs.run_class(scale, scene))


def auto_warmup_max(scale, scene):
    """The most strain an auto warm-up discards: max_strain from a fresh
    start, max_strain_chained from the next higher rate's steady state."""
    warmup = accuracy_block(scale)["warmup"]
    if runs.chain_parent(scale, scene) is not None:
        return warmup.get("max_strain_chained", warmup["max_strain"])
    return warmup["max_strain"]


def planned_strains(scale, scene, expected_strain):
    """``(warmup, production, by_accuracy)`` of a run as planned: fixed ones,
    or with the accuracy block the expected ones (an auto warm-up is expected
    to discard its maximum: docs/stopping.md found no measured run steady
    sooner; a production with targets ``expected_strain``)."""
    warmup, strain = runs.warmup_strain(scale, scene), runs.production_strain(scale, scene)
    spec = production_spec(scale, scene)
    auto = bool(accuracy_block(scale).get("warmup"))
    if spec is None and not auto:
        return warmup, strain, False
    if auto:
        warmup = auto_warmup_max(scale, scene)
    if spec is not None:
        strain = expected_strain(spec, scene, check_every(scale))
    return warmup, strain, True


def longest_strains(scale, scene, expected_strain):
    """``(warmup, production)``: the most a run may discard and produce.
    Fixed strains are their planned ones; with accuracy rules the bounds the
    rules stop within. A cluster job asks for this and the segments cut it."""
    warmup, strain, by_accuracy = planned_strains(scale, scene, expected_strain)
    spec = production_spec(scale, scene)
    if by_accuracy and spec is not None:
        strain = spec["max_strain"]
    return warmup, strain
