# Run naming: the canonical path of a run and of its segments, the wildcard
# constraints, and the way back from a run's wildcards to its scene.
#
# A run is one scene (plan.runs.Scene): (alpha, phi, gammadot, mu, N) and its
# replica, plus the scale's integrator settings. Its path is canonical, stable
# and exact (plan/naming.py): alpha "1.02", phi "0.652", gammadot "1e-04", mu
# "inf" or "0.1", with more digits where a configured value needs them
# ("2.5e-04"), so the value a path hands to the engine is the configured one;
# replica k >= 1 adds ".replica~k" after N (replica 0 has none, so a scale
# without replicas keeps its paths).

from plan import naming
from plan import runs as plan_runs

RUN_PATH = ("results/{scale}/runs/alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/"
            "mu~{mu}/N~{N}{replica}.nc")
#: The same path without its folder and extension (logs and benchmarks).
RUN_NAME = RUN_PATH[len("results/{scale}/runs/"):-len(".nc")]


wildcard_constraints:
    scale=r"[A-Za-z0-9_-]+",
    alpha=naming.ALPHA_PATTERN,
    phi=naming.PHI_PATTERN,
    gammadot=naming.RATE_PATTERN,
    mu=naming.MU_PATTERN,
    N=r"[0-9]+",
    replica=naming.REPLICA_PATTERN,
    figure=r"fig[0-9]+",


fmt_alpha = naming.alpha_text
fmt_phi = naming.phi_text
fmt_rate = naming.rate_text
fmt_mu = naming.mu_text


def scene_path(scene, scale=None):
    """The run file of a scene (plan.runs.Scene)."""
    return RUN_PATH.format(scale=scale or SCALE, alpha=fmt_alpha(scene.alpha),
                           phi=fmt_phi(scene.phi), gammadot=fmt_rate(scene.gammadot),
                           mu=fmt_mu(scene.mu), N=int(scene.N),
                           replica=naming.replica_text(scene.replica))


def wildcards_scene(wildcards):
    """The scene a run's wildcards name (the path's values, exactly)."""
    return plan_runs.Scene(
        alpha=naming.read(wildcards.alpha), phi=naming.read(wildcards.phi),
        gammadot=naming.read(wildcards.gammadot), mu=naming.read(wildcards.mu),
        N=int(wildcards.N), replica=naming.replica_index(wildcards.replica))


def phi_J_path(alpha):
    return f"results/{SCALE}/phi_J/alpha~{fmt_alpha(alpha)}.nc"


#: Where segment k of the K jobs of a run leaves its state (temporary: deleted
#: once the next job has used it).
SEGMENT_PATH = RUN_PATH[:-len(".nc")] + ".segment~{segment}-of-{segments}.npz"


wildcard_constraints:
    segment=r"[0-9]+",
    segments=r"[0-9]+",


def segment_path(wildcards, segment, segments):
    return SEGMENT_PATH.format(
        scale=wildcards.scale, alpha=wildcards.alpha, phi=wildcards.phi,
        gammadot=wildcards.gammadot, mu=wildcards.mu, N=wildcards.N,
        replica=wildcards.replica, segment=segment, segments=segments)
