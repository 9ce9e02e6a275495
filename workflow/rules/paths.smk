# Run naming: the canonical path of a run and of its segments, the wildcard
# constraints, and the way back from a path to its wildcards.
#
# A run is one scene: (alpha, phi, gammadot, mu, N) plus the scale's integrator
# settings. Its path is canonical and stable: numbers are always formatted the
# same way (alpha "1.02", phi "0.652", gammadot "1e-04", mu "inf" or "0.1").

import math
import re
import types

RUN_PATH = ("results/{scale}/runs/alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/"
            "mu~{mu}/N~{N}.nc")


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
