"""The figures' design facts that the workflow needs too: one home for each.

The workflow (``workflow/rules/figure_runs.smk``) reads this module to choose
the runs of each figure; the figure modules read it to select what they draw
from those runs. A density floor or a reference rate changed here changes
both. What a user sets for a scale (the densities, rates, N of config.yaml)
stays in config.yaml; this module holds what does not change with the scale.

Plain Python on purpose: Snakemake imports it while it builds the DAG, so it
must not import matplotlib, numba or the rest of the figures package
(``figures/__init__.py`` is empty).
"""
import math

#: Every figure of the study, in order: the module ``figures/<name>.py`` and
#: the workflow's target ``<name>``.
FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11")

#: The spheres and the one ellipsoid whose density sweeps the figures against
#: phi show (figs 2, 3, 4, 7, 9b, 10); every scale must run both.
SPHERE_ALPHA = 1.0
ELLIPSOID_ALPHA = 1.02
SWEPT_ALPHAS = (SPHERE_ALPHA, ELLIPSOID_ALPHA)

#: The spheres' reference rate of figs 4 and 10 (the study's 1e-5): the figure
#: draws the spheres at the run rate nearest it, the workflow runs the sweep
#: rate nearest it.
SPHERES_REFERENCE_RATE = 1e-5

#: The lowest density each panel against phi shows: the workflow runs the
#: densities of ``phis`` from this one up, the figure draws them.
PHI_MIN = {"fig4": 0.60, "fig7": 0.58, "fig10": 0.50}

#: Fig 9b's common density: spheres and alpha = 1.02 at the same phi, the
#: whole rate ladder.
FIG9_COMMON_PHI = 0.648


def nearest_rate(rates, target):
    """The rate of ``rates`` nearest ``target`` on a log scale (the first of
    two equally near)."""
    rates = [float(g) for g in rates]
    return min(rates, key=lambda g: abs(math.log(g / target)))


def densities_from(figure, phis):
    """The densities of ``phis`` that a figure against phi shows (from
    ``PHI_MIN[figure]`` up)."""
    floor = PHI_MIN[figure]
    return [p for p in phis if p >= floor]
