"""The summary quantities of a run as functions of its stored series.

A run file (``engine/output.py``) holds the raw sums each sample measured
(``p_series``, ``v2_series``, ``contacts_series``, ...) and the summary
values ``engine.measure.summarise`` computed from their time averages. Each
summary value is a smooth function of those averages; ``QUANTITIES`` states
each function once on the reader's side, so that the analysis can recompute
a value's error from the series (analysis/errors.py) and the run viewer
(figures/run.py) can draw the instantaneous value of every sample. The
functions take a dict of series (per sample, or their averages), the shear
rate ``g`` and ``N``:

    v_over_w = sqrt(<v2>) / sqrt(<w2>),
    W = (sqrt(<w~2^2>) + sqrt(<w~3^2>)) / (2 sqrt(<w~1^2>)),
    frac_T = <vT2> / (<vT2> + 2 <vTR> + <vR2>),  (frac_X, frac_R alike),
    gRT = <vTR> / (sqrt(<vT2>) sqrt(<vR2>)),
    vC_over_gammadot = sqrt((<vT2> + 2 <vTR> + <vR2>) / <contacts>) / g,
    z = 2 <contacts> / N, eta = <sigma> / g, wz_over_gammadot = <wz> / g,

the others the mean of their own series. That they are the engine's
functions is tested on a real run file (tests/test_run_viewer.py: each
function of the averaged series equals the file's summary value to 1e-12).
"""
import numpy as np


def _sqrt(x):
    with np.errstate(invalid="ignore"):
        return np.sqrt(np.where(np.asarray(x) >= 0, x, np.nan))


def _W(wbody2):
    """(w~2_rms + w~3_rms) / (2 w~1_rms), body axis 1 the symmetry axis."""
    rms = _sqrt(wbody2)
    return (rms[..., 1] + rms[..., 2]) / (2.0 * rms[..., 0])


def _total(s):
    """T + X + R of the contact sums."""
    return s["vT2"] + 2.0 * s["vTR"] + s["vR2"]


#: Quantity -> (series it is a function of, function of a dict of those
#: series (per sample, or their averages), the shear rate and N).
QUANTITIES = {
    "p": (("p",), lambda s, g, n: s["p"]),
    "sigma": (("sigma",), lambda s, g, n: s["sigma"]),
    "eta": (("sigma",), lambda s, g, n: s["sigma"] / g),
    "power_in": (("power_in",), lambda s, g, n: s["power_in"]),
    "v": (("v2",), lambda s, g, n: _sqrt(s["v2"])),
    "w": (("w2",), lambda s, g, n: _sqrt(s["w2"])),
    "v_over_w": (("v2", "w2"), lambda s, g, n: _sqrt(s["v2"]) / _sqrt(s["w2"])),
    "W": (("wbody2",), lambda s, g, n: _W(s["wbody2"])),
    "wz_over_gammadot": (("wz",), lambda s, g, n: s["wz"] / g),
    "frac_T": (("vT2", "vTR", "vR2"), lambda s, g, n: s["vT2"] / _total(s)),
    "frac_X": (("vT2", "vTR", "vR2"), lambda s, g, n: 2.0 * s["vTR"] / _total(s)),
    "frac_R": (("vT2", "vTR", "vR2"), lambda s, g, n: s["vR2"] / _total(s)),
    "gRT": (("vT2", "vTR", "vR2"),
            lambda s, g, n: s["vTR"] / (_sqrt(s["vT2"]) * _sqrt(s["vR2"]))),
    "vC_over_gammadot": (("vT2", "vTR", "vR2", "contacts"),
                         lambda s, g, n: _sqrt(_total(s) / s["contacts"]) / g),
    "z": (("contacts",), lambda s, g, n: 2.0 * s["contacts"] / n),
    "power_dissipated": (("power_dissipated",), lambda s, g, n: s["power_dissipated"]),
    "power_balance": (("power_in", "power_dissipated"),
                      lambda s, g, n: s["power_in"] - s["power_dissipated"]),
    "elastic_energy": (("elastic_energy",), lambda s, g, n: s["elastic_energy"]),
    "kinetic_energy": (("kinetic_energy",), lambda s, g, n: s["kinetic_energy"]),
}


def scene_of(ds):
    """``(gammadot, N)`` of a run file."""
    return float(ds.attrs["gammadot"]), int(ds.attrs["N"])


def available(ds):
    """Quantities whose series the run file holds."""
    return [name for name, (needs, _) in QUANTITIES.items()
            if all(f"{k}_series" in ds for k in needs)]
