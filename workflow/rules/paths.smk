# Run naming: the canonical path of a run and of its segments, the wildcard
# constraints, and the way back from a path to its wildcards.
#
# A run is one scene: (alpha, phi, gammadot, mu, N) plus the scale's integrator
# settings. Its path is canonical, stable and exact (plan/naming.py): alpha
# "1.02", phi "0.652", gammadot "1e-04", mu "inf" or "0.1", with more digits
# where a configured value needs them ("2.5e-04"), so the value a path hands
# to the engine is the configured one.

import re
import types

from plan import naming

RUN_PATH = ("results/{scale}/runs/alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/"
            "mu~{mu}/N~{N}.nc")


wildcard_constraints:
    scale=r"[A-Za-z0-9_-]+",
    alpha=naming.ALPHA_PATTERN,
    phi=naming.PHI_PATTERN,
    gammadot=naming.RATE_PATTERN,
    mu=naming.MU_PATTERN,
    N=r"[0-9]+",
    figure=r"fig[0-9]+",


fmt_alpha = naming.alpha_text
fmt_phi = naming.phi_text
fmt_rate = naming.rate_text
fmt_mu = naming.mu_text


def run_path(alpha, phi, gammadot, mu=float("inf"), N=None):
    return RUN_PATH.format(scale=SCALE, alpha=fmt_alpha(alpha), phi=fmt_phi(phi),
                           gammadot=fmt_rate(gammadot), mu=fmt_mu(mu),
                           N=S["N"] if N is None else N)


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
        gammadot=wildcards.gammadot, mu=wildcards.mu, N=wildcards.N, segment=segment,
        segments=segments)


def _path_regex(pattern):
    """A regex matching the paths of ``pattern``, its wildcards as groups."""
    pieces = re.split(r"\{(\w+)\}", pattern)
    return re.compile("".join(
        f"(?P<{piece}>[^/]+)" if k % 2 else re.escape(piece)
        for k, piece in enumerate(pieces)))


_RUN_PATH_RE = _path_regex(RUN_PATH)


def run_wildcards(path):
    """The wildcards of a grid run's canonical path (as the rules see them)."""
    match = _RUN_PATH_RE.fullmatch(path)
    if match is None:
        raise ValueError(f"not a run path: {path}")
    return types.SimpleNamespace(**match.groupdict())
