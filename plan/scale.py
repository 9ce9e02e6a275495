"""A scale's settings as the run plan reads them (one entry of config.yaml's
``scales``, already checked against workflow/schemas/config.schema.yaml).

``Scale`` holds the lists that decide which runs exist (rates, densities,
aspect ratios, replicas) in sorted, typed form, so the plan's functions
(``plan.runs``, ``plan.schedule``) are pure functions of it and of the known
``phi_J``. Nothing here reads a file or knows Snakemake.
"""
import math
from dataclasses import dataclass, field

#: The roles a run plays in the study (docs/figures.md), each with its own
#: replica count (``replicas`` of a scale):
#:
#: - ``ladder``: the rate ladders at phi_J(alpha) of the N runs (figs 3c, 5, 6,
#:   8, 9a, 11a/b) and at fig 9b's common density;
#: - ``wz``: fig 11c's ladders (at phi_J of ``alphas_wz``, N = N_large);
#: - ``sweeps``: the density sweeps of figs 2, 3, 4, 7, 10;
#: - ``scans``: the phi_J scans (and the spheres' reference densities).
ROLES = ("ladder", "wz", "sweeps", "scans")
#: The roles whose runs are at N (they share runs: a sweep density or a scan
#: density may be phi_J); ``wz`` is N_large's.
N_ROLES = ("ladder", "sweeps", "scans")


def _close(a, b):
    return math.isclose(float(a), float(b), rel_tol=0, abs_tol=1e-9)


@dataclass(frozen=True)
class Scale:
    """One scale's settings (``Scale.from_settings(name, config["scales"][name])``)."""

    name: str
    N: int
    N_large: int
    rates: tuple
    sweep_rates: tuple
    scan_rates: tuple
    alphas: tuple
    alphas_wz: tuple
    phis: tuple
    phi_scan: tuple
    phi_J: dict
    mu_capped: float
    chain_init: bool
    seed: int
    warmup_strain: float
    warmup_strain_chained: float
    production_strain: float
    replicas: dict = field(default_factory=lambda: dict.fromkeys(ROLES, 1))
    #: The most threads a run may ask for, and from how many expected hours
    #: on one thread it does (``threads`` of a scale; plan.schedule.threads_for).
    most_threads: int = 1
    threads_from_hours: float = math.inf
    #: Each of a scene's K replicas produces production_strain / K
    #: (plan.runs.production_strain).
    ensemble_production: bool = False
    #: The critical path the estimate plans replicas for (days; inf: none).
    wall_time_target_days: float = math.inf
    settings: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_settings(cls, name, settings):
        """The scale ``name`` from its config.yaml entry."""
        rates = tuple(sorted(float(g) for g in settings["gammadots"]))
        replicas = dict.fromkeys(ROLES, 1)
        replicas.update({role: int(k) for role, k in (settings.get("replicas") or {}).items()})
        return cls(
            name=name, N=int(settings["N"]), N_large=int(settings["N_large"]), rates=rates,
            sweep_rates=tuple(sorted(float(g) for g in settings.get("sweep_gammadots", rates))),
            scan_rates=tuple(sorted(float(g) for g in settings.get("scan_gammadots", rates))),
            alphas=tuple(float(a) for a in settings["alphas"]),
            alphas_wz=tuple(float(a) for a in settings.get("alphas_wz", ())),
            phis=tuple(float(p) for p in settings["phis"]),
            phi_scan=tuple(float(p) for p in settings["phi_scan"]),
            phi_J={float(a): float(p) for a, p in settings["phi_J"].items()},
            mu_capped=float(settings["mu_capped"]), chain_init=bool(settings["chain_init"]),
            seed=int(settings["seed"]), warmup_strain=float(settings["warmup_strain"]),
            warmup_strain_chained=float(settings.get("warmup_strain_chained",
                                                     settings["warmup_strain"])),
            production_strain=float(settings["production_strain"]), replicas=replicas,
            most_threads=int((settings.get("threads") or {}).get("most", 1)),
            threads_from_hours=float((settings.get("threads") or {}).get("from_hours",
                                                                         math.inf)),
            ensemble_production=bool(settings.get("ensemble_production", False)),
            wall_time_target_days=float(settings.get("wall_time_target_days", math.inf)),
            settings=settings)

    def problems(self):
        """What is inconsistent in these settings (one line each; none: [])."""
        out = []
        shared = {role: self.replicas_of(role) for role in N_ROLES}
        if self.ensemble_production and len(set(shared.values())) > 1:
            out.append(f"scales.{self.name}.ensemble_production: replicas of "
                       + ", ".join(f"{r} ({k})" for r, k in shared.items())
                       + " must be equal (their runs are shared, and a run's production "
                       "strain is production_strain / K)")
        return out

    def configured_phi_J(self, alpha):
        """phi_J(alpha) as configured, or None (then a scan determines it)."""
        for key, value in self.phi_J.items():
            if _close(key, alpha):
                return value
        return None

    def replicas_of(self, role):
        """How many independent replicas each scene of ``role`` runs."""
        return self.replicas.get(role, 1)
