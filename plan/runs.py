"""The run plan: which runs each figure needs, which run each starts from, and
what each discards and produces, as pure functions of a scale's settings
(``plan.scale.Scale``) and the known phi_J.

A run is a ``Scene``: (alpha, phi, gammadot, mu, N) and its replica (replica
k runs with seed ``seed + k``, and at a lower rate starts from replica k at
the next higher rate). The workflow turns scenes into paths and rules
(workflow/rules/figure_runs.smk); the estimate and the cluster runtimes use
the same functions, so what is planned is what is run.

Which runs a figure needs is docs/figures.md; the design facts behind it
(the swept aspect ratios, density floors, reference rate) are
``figures.spec``, a plain module the figures read too.

Tests: tests/test_plan.py (every figure's scenes at the quick and paper
scales, chains, replicas, warm-ups, the scans).
"""
import math
from dataclasses import dataclass, replace

from figures import spec as figure_spec

from .scale import ROLES  # noqa: F401  (the roles' names, for readers of this module)

INF = math.inf


def _near(a, b):
    return math.isclose(float(a), float(b), rel_tol=0, abs_tol=1e-9)


def _same_rate(a, b):
    return math.isclose(float(a), float(b), rel_tol=1e-9)


@dataclass(frozen=True, order=True)
class Scene:
    """One run: its scene and its replica (0 is the only one of a scale
    without replicas)."""

    alpha: float
    phi: float
    gammadot: float
    mu: float = INF
    N: int = 0
    replica: int = 0

    def at_rate(self, gammadot):
        return replace(self, gammadot=float(gammadot))


def seed_of(scale, scene):
    """The seed of a run: the scale's seed plus its replica index."""
    return scale.seed + scene.replica


def _replicated(scenes, count):
    """Replicas 0 .. count-1 of each scene."""
    return [replace(s, replica=k) for s in scenes for k in range(count)]


def nearest_rate(scale, target):
    """The sweep rate nearest ``target`` on a log scale."""
    return figure_spec.nearest_rate(scale.sweep_rates, target)


def spanning_rates(scale):
    """Lowest, middle and highest sweep rate: the scale's stand-in for fig
    2's 1e-8, 1e-6, 1e-4."""
    rates = scale.sweep_rates
    return sorted({rates[0], rates[len(rates) // 2], rates[-1]})


def sphere_reference_phis(scale):
    """Sphere densities whose pressures give the reference exponent q of the
    equal-exponent criterion (at phi_J(1.00) and around it)."""
    reference = scale.configured_phi_J(figure_spec.SPHERE_ALPHA)
    return set(scale.phis) | ({reference} if reference is not None else set(scale.phi_scan))


def scanned_alphas(scale):
    """The aspect ratios whose phi_J is determined from a scan."""
    return [a for a in sorted(set(scale.alphas) | set(scale.alphas_wz))
            if scale.configured_phi_J(a) is None]


def phi_J_scan_scenes(scale, alpha):
    """Runs that determine phi_J(alpha): none if configured; else the scan
    densities at every scan rate, plus the spheres around their phi_J (for
    the reference exponent q of docs/model.md eq. (6.6))."""
    if scale.configured_phi_J(alpha) is not None:
        return []
    scan = [Scene(alpha, phi, g, N=scale.N) for phi in scale.phi_scan for g in scale.scan_rates]
    reference = [Scene(figure_spec.SPHERE_ALPHA, phi, g, N=scale.N)
                 for phi in sorted(sphere_reference_phis(scale)) for g in scale.scan_rates]
    return _replicated(scan + reference, scale.replicas_of("scans"))


def scene_rates(scale, scene):
    """The shear rates run at ``scene``'s (alpha, phi, mu, N), decided from
    the configuration alone (no phi_J determination needed): the ladder at
    phi_J(alpha), at fig 9b's common density and for the large-N runs; the
    sweep rates on the density sweeps (capped: alpha 1.02 only, fig 7); the
    scan rates on the phi_J scans and the spheres' reference densities. A
    rate that no role asks for marks a ladder run (a run at a determined
    phi_J that falls on a scan density)."""
    alpha, phi = scene.alpha, scene.phi
    rates = set()
    capped = not math.isinf(scene.mu)
    standard_N = int(scene.N) == scale.N
    if not standard_N:
        rates |= set(scale.rates)
    swept = (any(_near(alpha, a) for a in figure_spec.SWEPT_ALPHAS)
             and any(_near(phi, p) for p in scale.phis))
    if standard_N and swept and (not capped or _near(alpha, figure_spec.ELLIPSOID_ALPHA)):
        rates |= set(scale.sweep_rates)
    if standard_N and not capped:
        configured = scale.configured_phi_J(alpha)
        if configured is not None and _near(phi, configured):
            rates |= set(scale.rates)
        if (any(_near(alpha, a) for a in figure_spec.SWEPT_ALPHAS)
                and _near(phi, figure_spec.FIG9_COMMON_PHI)):
            rates |= set(scale.rates)
        if (_near(alpha, figure_spec.SPHERE_ALPHA) and scanned_alphas(scale)
                and any(_near(phi, p) for p in sphere_reference_phis(scale))):
            rates |= set(scale.scan_rates)
        if configured is None:
            on_scan = any(_near(phi, p) for p in scale.phi_scan)
            rates |= set(scale.scan_rates) if on_scan else set(scale.rates)
    if not any(_same_rate(scene.gammadot, g) for g in rates):
        rates = set(scale.rates)
    return sorted(rates)


def figure_scenes(scale, figure, phi_J):
    """The runs ``figure`` needs (docs/figures.md) within the scale's grid,
    each with its role's replicas. ``phi_J(alpha)``: phi_J on the run grid
    (configured, determined, or the estimate's stand-in)."""
    a_sphere, a_ellipsoid = figure_spec.SPHERE_ALPHA, figure_spec.ELLIPSOID_ALPHA
    N = scale.N

    def sweep(alphas, phis, rates, mu=INF):
        return _replicated([Scene(a, p, g, mu, N) for a in alphas for p in phis for g in rates],
                           scale.replicas_of("sweeps"))

    def ladder(alphas, role="ladder", size=N):
        return _replicated([Scene(a, phi_J(a), g, INF, size) for a in alphas
                            for g in scale.rates], scale.replicas_of(role))

    rates = scale.sweep_rates
    reference = [nearest_rate(scale, figure_spec.SPHERES_REFERENCE_RATE)]
    if figure == "fig2":
        return sweep([a_sphere, a_ellipsoid], scale.phis, spanning_rates(scale))
    if figure == "fig3":
        return sweep([a_sphere, a_ellipsoid], scale.phis, rates) + ladder([a_ellipsoid])
    if figure == "fig4":
        dense = figure_spec.densities_from("fig4", scale.phis)
        return sweep([a_sphere], dense, reference) + sweep([a_ellipsoid], dense, rates)
    if figure in ("fig5", "fig6"):
        return ladder(scale.alphas)
    if figure == "fig7":
        dense = figure_spec.densities_from("fig7", scale.phis)
        return (sweep([a_ellipsoid], dense, rates)
                + sweep([a_ellipsoid], dense, rates, scale.mu_capped))
    if figure == "fig8":
        return ladder([a_sphere, a_ellipsoid])
    if figure == "fig9":
        common = _replicated([Scene(a, figure_spec.FIG9_COMMON_PHI, g, INF, N)
                              for a in (a_sphere, a_ellipsoid) for g in scale.rates],
                             scale.replicas_of("ladder"))
        return ladder([a_sphere, a_ellipsoid]) + common
    if figure == "fig10":
        loose = figure_spec.densities_from("fig10", scale.phis)
        return sweep([a_sphere], loose, reference) + sweep([a_ellipsoid], loose, rates)
    if figure == "fig11":
        return ladder(scale.alphas) + ladder(scale.alphas_wz, "wz", scale.N_large)
    raise ValueError(f"unknown figure {figure}")


def phi_J_alphas(scale, figure):
    """The aspect ratios whose phi_J a figure's dataset records."""
    if figure in ("fig5", "fig6"):
        return list(scale.alphas)
    if figure == "fig11":
        return sorted(set(scale.alphas) | set(scale.alphas_wz))
    return list(figure_spec.SWEPT_ALPHAS)


def all_scenes(scale, phi_J):
    """Every run of the scale: the figures' and the phi_J scans', once each."""
    scenes = {s for figure in figure_spec.FIGURES for s in figure_scenes(scale, figure, phi_J)}
    scenes |= {s for alpha in scanned_alphas(scale) for s in phi_J_scan_scenes(scale, alpha)}
    return sorted(scenes)


def chain_parent(scale, scene):
    """The run ``scene`` starts from: the same replica at the next higher of
    its scene's rates (scene_rates), if the scale chains; else None (a fresh,
    relaxed start)."""
    if not scale.chain_init:
        return None
    higher = [g for g in scene_rates(scale, scene) if g > scene.gammadot * (1 + 1e-9)]
    return scene.at_rate(higher[0]) if higher else None


def chain_of(scale, scene):
    """``scene`` and the runs above it that it starts from, lowest rate first."""
    chain = [scene]
    while (parent := chain_parent(scale, chain[-1])) is not None:
        chain.append(parent)
    return chain


def with_chains(scale, scenes):
    """``scenes`` and every run they start from, once each, sorted."""
    return sorted({s for scene in scenes for s in chain_of(scale, scene)})


def warmup_strain(scale, scene):
    """The discarded warm-up strain of a run: shorter when it starts from the
    steady state at the next higher rate (warmup_strain_chained) than from a
    fresh, relaxed start (warmup_strain)."""
    if chain_parent(scale, scene) is not None:
        return scale.warmup_strain_chained
    return scale.warmup_strain


def replica_count(scale, scene):
    """How many replicas of ``scene``'s scene the plan runs: the ``wz``
    count for an N_large run, else the ladder's (with ensemble production
    the roles of N have one count: ``Scale.problems``)."""
    role = "wz" if run_class(scale, scene) == "N_large" else "ladder"
    return scale.replicas_of(role)


def production_strain(scale, scene):
    """The production strain of one run: the scale's, or with
    ``ensemble_production`` its share ``production_strain / K`` of the
    ensemble of K replicas, so that the ensemble produces what one run
    would (its error that of one run: the error of a mean falls as one over
    the root of the strain, summed over replicas; docs/replicas.md)."""
    if not scale.ensemble_production:
        return scale.production_strain
    return scale.production_strain / replica_count(scale, scene)


def run_class(scale, scene):
    """``N_large``: the large runs of fig 11c (N = N_large where it differs
    from N); else ``N`` (the runs every other figure reads)."""
    large = int(scene.N) == scale.N_large and scale.N_large != scale.N
    return "N_large" if large else "N"


def replicas_check_scenes(scale, phi_J):
    """The runs of the replicas check (docs/replicas.md): fig 11c's scenes
    (``alphas_wz`` at phi_J, every rate) once at N_large and as the
    ``replicas_check.replicas`` replicas of N; ValueError where the scale has
    no ``replicas_check`` block."""
    block = scale.settings.get("replicas_check")
    if not block:
        raise ValueError(f"scale {scale.name} has no replicas_check block (config.yaml)")
    scenes = [Scene(a, phi_J(a), g, INF, scale.N) for a in scale.alphas_wz for g in scale.rates]
    large = [replace(s, N=scale.N_large) for s in scenes]
    return large + _replicated(scenes, int(block["replicas"]))


def headline_scenes(scale, phi_J):
    """The study's headline runs: the rate ladders at phi_J of the spheres
    and of alpha = 1.02, down to the scale's lowest rate (what the study's
    values at gammadot -> 0 rest on: docs/figures.md, figs 3c, 8, 9a, 11a/b).
    They are fig 8's runs."""
    return figure_scenes(scale, "fig8", phi_J)


def error_check_scenes(scale):
    """The runs of the error check (docs/errors.md): each scene of the
    scale's ``error_check.scenes`` (alpha, phi, gammadot; N and mu the
    scale's N and no cap) as ``error_check.replicas`` independent replicas.
    Replica 0 is the scale's own run of that scene where it has one; at a
    lower rate each replica starts from its own chain (``chain_parent``).
    ValueError where the scale has no ``error_check`` block."""
    block = scale.settings.get("error_check")
    if not block:
        raise ValueError(f"scale {scale.name} has no error_check block (config.yaml)")
    scenes = [Scene(float(s["alpha"]), float(s["phi"]), float(s["gammadot"]), INF, scale.N)
              for s in block["scenes"]]
    return _replicated(scenes, int(block["replicas"]))
