# The figure-to-runs map: the runs each figure needs (docs/figures.md) within
# the scale's grid, the phi_J determinations behind them, and the rate chain
# (which run starts from which). The figures' design facts (density floors,
# reference rate, swept alphas) come from figures/spec.py, which the figures
# read too.

import math

FIGURES = list(figure_spec.FIGURES)


def nearest_rate(target):
    """The sweep rate nearest ``target`` on a log scale."""
    return figure_spec.nearest_rate(SWEEP_RATES, target)


def spanning_rates():
    """Lowest, middle and highest sweep rate: the scale's stand-in for fig 2's
    1e-8, 1e-6, 1e-4."""
    return sorted({SWEEP_RATES[0], SWEEP_RATES[len(SWEEP_RATES) // 2], SWEEP_RATES[-1]})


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


def phi_J_runs(alpha):
    """Runs that determine phi_J(alpha): none if configured; else the scan
    densities at every rate, plus the spheres around their phi_J (for the
    reference exponent q of docs/model.md eq. (6.6))."""
    if configured_phi_J(alpha) is not None:
        return []
    scan = [run_path(alpha, phi, g) for phi in S["phi_scan"] for g in SCAN_RATES]
    reference_runs = [run_path(1.0, phi, g) for phi in sorted(sphere_reference_phis())
                      for g in SCAN_RATES]
    return scan + reference_runs


def sphere_reference_phis():
    """Sphere densities whose pressures give the reference exponent q of the
    equal-exponent criterion (at phi_J(1.00) and around it)."""
    reference = configured_phi_J(1.0)
    return set(S["phis"]) | ({reference} if reference is not None else set(S["phi_scan"]))


def scanned_alphas():
    """The aspect ratios whose phi_J is determined from a scan."""
    return [a for a in sorted(set(S["alphas"]) | set(S["alphas_wz"]))
            if configured_phi_J(a) is None]


def scene_rates(alpha, phi, mu, N, gammadot):
    """The shear rates run at one scene, decided from the configuration alone
    (no phi_J determination needed): the ladder at phi_J(alpha), at fig 9b's
    common density and for the large-N runs; the sweep rates on the density
    sweeps (capped: alpha 1.02 only, fig 7); the scan rates on the phi_J
    scans and the spheres' reference densities.
    A rate of the ladder that no role asks for marks a ladder run (the run
    at a determined phi_J that falls on a scan density)."""
    def near(a, b):
        return math.isclose(a, b, rel_tol=0, abs_tol=1e-9)

    rates = set()
    capped = not math.isinf(mu)
    standard_N = int(N) == int(S["N"])
    if not standard_N:
        rates |= set(RATES)
    swept = any(near(alpha, a) for a in SWEPT_ALPHAS) and any(near(phi, p) for p in S["phis"])
    if standard_N and swept and (not capped or near(alpha, figure_spec.ELLIPSOID_ALPHA)):
        rates |= set(SWEEP_RATES)
    if standard_N and not capped:
        configured = configured_phi_J(alpha)
        if configured is not None and near(phi, configured):
            rates |= set(RATES)
        fig9_common = near(phi, figure_spec.FIG9_COMMON_PHI)
        if any(near(alpha, a) for a in SWEPT_ALPHAS) and fig9_common:
            rates |= set(RATES)
        if near(alpha, figure_spec.SPHERE_ALPHA) and scanned_alphas() \
                and any(near(phi, p) for p in sphere_reference_phis()):
            rates |= set(SCAN_RATES)
        if configured is None:
            on_scan = any(near(phi, p) for p in S["phi_scan"])
            rates |= set(SCAN_RATES) if on_scan else set(RATES)
    if not any(math.isclose(gammadot, g, rel_tol=1e-9) for g in rates):
        rates = set(RATES)
    return sorted(rates)


def runs_for(figure, phi_J=phi_J_of):
    """Run files a figure needs (docs/figures.md), within this scale's grid.
    ``phi_J``: the function giving phi_J(alpha) on the run grid (the estimate
    passes one that needs no simulation)."""
    a_sphere, a_ellipsoid = figure_spec.SPHERE_ALPHA, figure_spec.ELLIPSOID_ALPHA
    by_phi = lambda alphas, phis, rates, mu=math.inf: [
        run_path(a, p, g, mu) for a in alphas for p in phis for g in rates]
    sweep = SWEEP_RATES
    at_phi_J = lambda alphas, N=None: [
        run_path(a, phi_J(a), g, N=N) for a in alphas for g in RATES]
    reference = nearest_rate(figure_spec.SPHERES_REFERENCE_RATE)
    if figure == "fig2":
        return by_phi([a_sphere, a_ellipsoid], S["phis"], spanning_rates())
    if figure == "fig3":
        return (by_phi([a_sphere, a_ellipsoid], S["phis"], sweep)
                + at_phi_J([a_ellipsoid]))
    if figure == "fig4":
        dense = figure_spec.densities_from("fig4", S["phis"])
        return by_phi([a_sphere], dense, [reference]) + by_phi([a_ellipsoid], dense, sweep)
    if figure in ("fig5", "fig6"):
        return at_phi_J(S["alphas"])
    if figure == "fig7":
        dense = figure_spec.densities_from("fig7", S["phis"])
        return (by_phi([a_ellipsoid], dense, sweep)
                + by_phi([a_ellipsoid], dense, sweep, S["mu_capped"]))
    if figure == "fig8":
        return at_phi_J([a_sphere, a_ellipsoid])
    if figure == "fig9":
        return at_phi_J([a_sphere, a_ellipsoid]) + by_phi([a_sphere, a_ellipsoid],
                                                          [figure_spec.FIG9_COMMON_PHI], RATES)
    if figure == "fig10":
        loose = figure_spec.densities_from("fig10", S["phis"])
        return by_phi([a_sphere], loose, [reference]) + by_phi([a_ellipsoid], loose, sweep)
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
        figure, SWEPT_ALPHAS)
    return [phi_J_path(a) for a in alphas]


def init_from(wildcards):
    """The steady state at the next higher rate of the scene's rates
    (scene_rates), if chaining is on."""
    if not S["chain_init"]:
        return []
    rate = float(wildcards.gammadot)
    rates = scene_rates(float(wildcards.alpha), float(wildcards.phi), float(wildcards.mu),
                        int(wildcards.N), rate)
    higher = [g for g in rates if g > rate * (1 + 1e-9)]
    if not higher:
        return []
    return [RUN_PATH.format(scale=wildcards.scale, alpha=wildcards.alpha,
                            phi=wildcards.phi, gammadot=fmt_rate(higher[0]),
                            mu=wildcards.mu, N=wildcards.N)]


def run_warmup(wildcards):
    """The discarded warm-up strain of a grid run: shorter when it starts from
    the steady state at the next higher rate (warmup_strain_chained) than
    from a fresh, relaxed start (warmup_strain)."""
    if init_from(wildcards):
        return S.get("warmup_strain_chained", S["warmup_strain"])
    return S["warmup_strain"]
