"""Our results against the study's: one row per entry of ``study.yaml``.

Every number of ours is read from the pipeline's datasets: ``runs.nc`` (runs
picked with ``analysis.aggregate.select``), ``extrapolations.nc`` (the fits
``Q = Q0 + a gammadot^b``: ``X_0``, ``X_0_err``, ``X_converged``) and
``phi_J.nc``. The study's values and the test of each row come from
``analysis/study.yaml`` (``analysis.study``); nothing else is typed in.

**Verdicts.** A number agrees when ``|ours - study| <= 2 ours_err + 0.05
|study|`` (the study gives no errors; the 5 % stands for its rounding and
its "≈"); bounds and ranges use the same tolerance on each bound, or, where
a statement says something is larger or smaller (``margin: significant``),
need ours beyond the bound by more than ``2 ours_err``. A trend is tested
from our data: the position of a peak (argmax over the grid) or of a break
of a two-line fit in a window, the sign of a fitted slope, each required to
stand out by more than two errors. A row holds when all its checks do: one
check that differs makes the row ``differs`` (``trend-differs``); otherwise
one that cannot be tested makes it ``not-comparable``. A check cannot be
tested when our data lack the runs, when its regime is not reached (the
lowest rate behind our number above the row's threshold, or no run inside
the study's range), or when a fit behind it did not converge; the note says
which, and ``ours`` is still given where it exists.

See docs/comparison.md for how to read the table.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from .aggregate import SCENE_COORDINATES, select
from .lsq import weighted_least_squares as _weighted_fit
from .lsq import weighted_polyfit as _weighted_polyfit

COLUMNS = ("id", "quantity", "where", "study", "ours", "ours_err", "gammadot_range", "N",
           "verdict", "note")
VERDICTS = ("agrees", "differs", "trend-agrees", "trend-differs", "not-comparable")
#: The relative part of the agreement rule.
RELATIVE = 0.05
#: Errors of ours in the agreement rule and in every significance test.
SIGMAS = 2.0
#: Between the notes of a row's checks (a line break in the Markdown table).
NOTE_SEPARATOR = " || "


class CompareError(ValueError):
    """An input of the comparison is malformed (one line naming it)."""


def tolerance(study, err):
    """``2 err + 0.05 |study|`` (an unknown error counts as 0)."""
    err = 0.0 if err is None or not np.isfinite(err) else float(err)
    return SIGMAS * err + RELATIVE * abs(float(study))


def agrees(ours, err, study):
    """The agreement rule for one number."""
    return abs(float(ours) - float(study)) <= tolerance(study, err)


@dataclass
class Item:
    """One number of ours with where it comes from."""

    value: float
    err: float
    alpha: float
    phi: float = math.nan
    gammadot: float = math.nan  # nan: not one run (an extrapolation, phi_J)
    mu: float = math.inf
    N: int = 0
    rates: tuple = ()  # every shear rate behind the number
    problem: str = ""  # why it cannot be used (a fit that did not converge)
    configured: bool = False
    text: str = ""  # where it comes from, if not one scene (a ratio)

    def key(self, name):
        return round(float(getattr(self, name)), 9)

    def run(self):
        return tuple(self.key(k) for k in ("alpha", "phi", "gammadot", "mu")) + (self.N,)

    def where(self):
        if self.text:
            return self.text
        parts = [f"alpha {self.alpha:g}"]
        if np.isfinite(self.phi):
            parts.append(f"phi {self.phi:g}")
        if np.isfinite(self.gammadot):
            parts.append(f"gammadot {self.gammadot:.0e}")
        if np.isfinite(self.mu):
            parts.append(f"mu {self.mu:g}")
        return ", ".join(parts)


@dataclass
class Gathered:
    """The items of a check, and why it cannot be tested (if so)."""

    items: list
    problems: list = field(default_factory=list)
    #: rates above max_rate had to stand in: the selection has nothing inside
    outside: bool = False


@dataclass
class Outcome:
    """A check's result: verdict ``agrees``, ``differs`` or ``not-comparable``."""

    verdict: str
    ours: str
    ours_err: str
    how: str  # how the test went (on our numbers, comparable or not)
    reasons: str = ""  # why it is not comparable
    rates: tuple = ()
    Ns: tuple = ()


# ---- the datasets


class Datasets:
    """runs.nc, extrapolations.nc and phi_J.nc, checked for the layout the
    comparison reads; ``names`` (their paths) go into the error messages."""

    def __init__(self, runs, extrapolations, phi_J,
                 names=("runs file", "extrapolations file", "phi_J file")):
        missing = [k for k in SCENE_COORDINATES if k not in runs.variables]
        if "run" not in runs.dims or missing:
            raise CompareError(f"compare: {names[0]} is not an aggregate of runs (no 'run' "
                               f"dimension or no {', '.join(missing) or 'run'}): make it "
                               "with python -m analysis aggregate")
        if not any(name.endswith("_0") for name in extrapolations.data_vars):
            raise CompareError(f"compare: {names[1]} has no fitted values X_0: make it with "
                               "python -m analysis extrapolate")
        if "phi_J" not in phi_J or "alpha" not in phi_J.dims:
            raise CompareError(f"compare: {names[2]} has no phi_J along alpha: make it with "
                               "python -m analysis merge-phi-j")
        self.runs, self.ex, self.phi_J = runs, extrapolations, phi_J
        values, counts = np.unique(runs["N"].values, return_counts=True)
        self.N = int(values[np.argmax(counts)]) if values.size else 0

    def rates(self):
        return np.unique(self.runs["gammadot"].values)

    def phi_J_used(self, alpha):
        hit = np.flatnonzero(np.isclose(self.phi_J["alpha"].values, alpha, atol=1e-9))
        if not hit.size:
            return None
        name = "phi_J_used" if "phi_J_used" in self.phi_J else "phi_J"
        return float(self.phi_J[name].values[hit[0]])

    def alphas(self, spec, source):
        """The aspect ratios a selection names."""
        alpha = spec.get("alpha", "all")
        if alpha in ("all", "ellipsoids"):
            pool = self.phi_J["alpha"].values if source == "phi_J" \
                else self.runs["alpha"].values
            values = sorted(float(a) for a in np.unique(pool))
            if alpha == "ellipsoids":
                values = [a for a in values if a > 1 + 1e-9]
        else:
            values = [float(a) for a in (alpha if isinstance(alpha, list) else [alpha])]
        lo, hi = spec.get("alpha_min", -math.inf), spec.get("alpha_max", math.inf)
        return [a for a in values if lo - 1e-9 <= a <= hi + 1e-9]


def _fmt_rate(g):
    return f"{g:.0e}"


def rate_range(rates):
    rates = sorted(set(float(g) for g in rates if np.isfinite(g)))
    if not rates:
        return ""
    if len(rates) == 1:
        return _fmt_rate(rates[0])
    return f"{_fmt_rate(rates[0])}..{_fmt_rate(rates[-1])}"


def _phi_ok(phi, spec):
    if "phi_min" in spec and phi < spec["phi_min"] - 1e-9:
        return False
    if "phi_max" in spec and phi > spec["phi_max"] + 1e-9:
        return False
    if "phi_below" in spec and phi >= spec["phi_below"] - 1e-9:
        return False
    return True


def _phi_text(spec):
    parts = []
    if "phi_min" in spec:
        parts.append(f"phi >= {spec['phi_min']:g}")
    if "phi_max" in spec:
        parts.append(f"phi <= {spec['phi_max']:g}")
    if "phi_below" in spec:
        parts.append(f"phi < {spec['phi_below']:g}")
    return " and ".join(parts)


# ---- gathering our numbers


def _run_items(data, spec, needs):
    """Runs of ``spec`` (every rate), each an Item; rates above
    ``needs['max_rate']`` are left out unless nothing else is there (then the
    problem says so and ``ours`` is still shown)."""
    variable, sign = spec["variable"], float(spec.get("sign", 1))
    mu, N = float(spec.get("mu", math.inf)), int(spec.get("N", data.N))
    if variable not in data.runs:
        return Gathered([], [f"runs.nc has no {variable}"])
    items, problems = [], []
    for alpha in data.alphas(spec, "runs"):
        scene = {"alpha": alpha, "mu": mu, "N": N}
        phi = spec.get("phi")
        if phi == "phi_J":
            phi = data.phi_J_used(alpha)
            if phi is None:
                problems.append(f"no phi_J for alpha {alpha:g}")
                continue
        if phi not in (None, "lowest"):
            scene["phi"] = float(phi)
        runs = select(data.runs, **scene)
        err_name = f"{variable}_err"
        for k in range(runs.sizes["run"]):
            value = float(runs[variable].values[k])
            err = float(runs[err_name].values[k]) if err_name in runs else math.nan
            run_phi = float(runs["phi"].values[k])
            if not np.isfinite(value) or not _phi_ok(run_phi, spec):
                continue
            g = float(runs["gammadot"].values[k])
            items.append(Item(sign * value, err, alpha, run_phi, g, mu, N, (g,)))
    if spec.get("phi") == "lowest" and items:
        lowest = {}
        for item in items:
            lowest[item.alpha] = min(lowest.get(item.alpha, math.inf), item.phi)
        items = [i for i in items if np.isclose(i.phi, lowest[i.alpha])]
    if not items:
        where = [", ".join(f"alpha {a:g}" for a in data.alphas(spec, "runs")) or "no alpha"]
        if spec.get("phi") not in (None, "lowest"):
            where.append(f"phi {spec['phi']}")
        where += [_phi_text(spec)] if _phi_text(spec) else []
        where += [f"mu {mu:g}"] if np.isfinite(mu) else []
        problems.append(f"no runs of {variable} at {', '.join(where)}, N {N}")
        return Gathered([], problems)
    max_rate = needs.get("max_rate")
    if max_rate is not None:
        inside = [i for i in items if i.gammadot <= max_rate * (1 + 1e-9)]
        if inside:
            items = inside
        else:
            return Gathered(items, problems, outside=True)
    return Gathered(items, problems)


def _choose_rates(sides, choice):
    """Apply a rate choice to the item lists of one or more sides (the
    sides of a ratio share the choice of ``lowest_common``)."""
    if choice == "all":
        return sides, []
    every = [i for side in sides for i in side]
    if not every:
        return sides, []
    if choice == "lowest_common":
        groups = {}
        for i in every:
            groups.setdefault((i.key("alpha"), i.key("phi"), i.key("mu")), set()).add(
                i.key("gammadot"))
        common = set.intersection(*groups.values())
        if not common:
            return [[] for _ in sides], ["no shear rate common to " +
                                         ", ".join(f"alpha {a:g} phi {p:g}"
                                                   for a, p, _ in groups)]
        target = min(common)
    elif choice == "lowest":
        target = min(i.key("gammadot") for i in every)
    elif choice == "highest":
        target = max(i.key("gammadot") for i in every)
    else:
        rates = np.unique([i.gammadot for i in every])
        target = round(float(rates[np.argmin(np.abs(np.log(rates / choice["nearest"])))]), 9)
    return [[i for i in side if i.key("gammadot") == target] for side in sides], []


def _rates_of_runs(data, alpha, phi, mu, N, variable):
    runs = select(data.runs, alpha=alpha, phi=phi, mu=mu, N=N)
    if variable not in runs:
        return ()
    ok = np.isfinite(runs[variable].values)
    return tuple(float(g) for g in runs["gammadot"].values[ok])


def _extrapolated_items(data, spec):
    variable, sign = spec["variable"], float(spec.get("sign", 1))
    mu, N = float(spec.get("mu", math.inf)), int(spec.get("N", data.N))
    ex, name = data.ex, f"{variable}_0"
    if name not in ex:
        return Gathered([], [f"extrapolations.nc has no {name} (no fit of {variable})"])
    items, problems = [], []
    for alpha in data.alphas(spec, "extrapolated"):
        phi = spec.get("phi")
        phi = data.phi_J_used(alpha) if phi == "phi_J" else float(phi)
        if phi is None:
            problems.append(f"no phi_J for alpha {alpha:g}")
            continue
        point = {}
        for dim, value in (("alpha", alpha), ("phi", phi), ("mu", mu), ("N", N)):
            if dim not in ex[name].dims:
                continue
            values = ex[dim].values.astype(float)
            hit = np.flatnonzero(np.isinf(values) if np.isinf(value)
                                 else np.isclose(values, value, rtol=1e-9, atol=1e-12))
            if not hit.size:
                point = None
                break
            point[dim] = int(hit[0])
        q0 = math.nan if point is None else float(ex[name].isel(point).values)
        rates = _rates_of_runs(data, alpha, phi, mu, N, variable)
        if not np.isfinite(q0):
            problems.append(f"no fit of {variable} at alpha {alpha:g}, phi {phi:g} "
                            f"({len(rates)} rates, a fit needs 4)")
            continue
        err = float(ex[f"{name}_err"].isel(point).values) if f"{name}_err" in ex \
            else math.nan
        conv_name = f"{variable}_converged"
        converged = bool(ex[conv_name].isel(point).values) if conv_name in ex else True
        problem = "" if converged else \
            f"the fit of {variable} at alpha {alpha:g}, phi {phi:g} did not converge"
        items.append(Item(sign * q0, err, alpha, phi, math.nan, mu, N, rates, problem))
    if not items and not problems:
        problems.append(f"no aspect ratio selected for {variable}")
    return Gathered(items, problems)


def _phi_J_items(data, spec):
    name = spec.get("field", "phi_J")
    ds = data.phi_J
    items, problems = [], []
    for alpha in data.alphas(spec, "phi_J"):
        hit = np.flatnonzero(np.isclose(ds["alpha"].values, alpha, atol=1e-9))
        if not hit.size:
            problems.append(f"no phi_J for alpha {alpha:g}")
            continue
        k = int(hit[0])
        configured = bool(ds["configured"].values[k]) if "configured" in ds else False
        if configured and spec.get("configured", True) is False:
            continue
        value = float(ds[name].values[k] if name in ds else ds["phi_J"].values[k])
        err = float(ds["phi_J_err"].values[k]) if "phi_J_err" in ds else math.nan
        rates = () if configured else tuple(
            float(g) for g in np.unique(select(data.runs, alpha=alpha, mu=math.inf,
                                               N=data.N)["gammadot"].values))
        items.append(Item(value, err, alpha, N=0 if configured else data.N, rates=rates,
                          configured=configured))
    if spec.get("configured", True) is False and not items and not problems:
        problems.append("phi_J is configured (an input) at every alpha: no determined "
                        "phi_J to test")
    return Gathered(items, problems)


def _single(data, spec, needs):
    source = spec["from"]
    if source == "runs":
        gathered = _run_items(data, spec, needs)
        sides, problems = _choose_rates([gathered.items], spec.get("rate", "all"))
        gathered.items = sides[0]
        gathered.problems += problems
        return gathered
    if source == "extrapolated":
        return _extrapolated_items(data, spec)
    return _phi_J_items(data, spec)


def _ratio_text(a, b):
    """Where a ratio comes from: shared values once, others as a/b."""
    parts = []
    for name, fmt in (("alpha", "g"), ("phi", "g"), ("gammadot", ".0e"), ("mu", "g")):
        x, y = getattr(a, name), getattr(b, name)
        if not (np.isfinite(x) or np.isfinite(y)):
            continue
        if name == "mu" and np.isinf(x) and np.isinf(y):
            continue
        same = (x == y) or np.isclose(x, y, rtol=1e-9, atol=0)
        parts.append(f"{name} {format(x, fmt)}" if same
                     else f"{name} {format(x, fmt)}/{format(y, fmt)}")
    return ", ".join(parts)


def _ratio(data, spec, needs):
    top, bottom = spec["ratio"]
    sides = [_run_items(data, part, needs) if part["from"] == "runs"
             else _single(data, part, needs) for part in (top, bottom)]
    problems = sides[0].problems + sides[1].problems
    outside = sides[0].outside or sides[1].outside
    lists = [side.items for side in sides]
    choices = [part.get("rate", "all") if part["from"] == "runs" else "all"
               for part in (top, bottom)]
    if "lowest_common" in choices:
        lists, more = _choose_rates(lists, "lowest_common")
        problems += more
    else:
        for k, choice in enumerate(choices):
            chosen, more = _choose_rates([lists[k]], choice)
            lists[k] = chosen[0]
            problems += more
    pair = spec.get("pair", [])
    if not pair and (len(lists[0]) > 1 or len(lists[1]) > 1):
        problems.append("a ratio without pairing keys needs one value on each side")
        return Gathered([], problems, outside)
    index = {tuple(i.key(k) for k in pair): i for i in lists[1]}
    items = []
    for a in lists[0]:
        b = index.get(tuple(a.key(k) for k in pair))
        if b is None or a.run() == b.run():
            continue
        value = a.value / b.value
        err = abs(value) * math.hypot(a.err / a.value, b.err / b.value)
        items.append(Item(value, err, a.alpha,
                          a.phi if np.isclose(a.phi, b.phi, equal_nan=True) else math.nan,
                          a.gammadot if np.isclose(a.gammadot, b.gammadot, equal_nan=True)
                          else math.nan, a.mu if a.mu == b.mu else math.nan, a.N,
                          tuple(sorted(set(a.rates) | set(b.rates))),
                          "; ".join(p for p in (a.problem, b.problem) if p),
                          text=_ratio_text(a, b)))
    if not items and lists[0] and lists[1]:
        problems.append("no pair of distinct runs for the ratio (numerator and denominator "
                        "are the same run, or share no " + (", ".join(pair) or "run") + ")")
    return Gathered(items, problems, outside)


def _exponent(data, spec, needs):
    gathered = _run_items(data, spec["exponent"], needs)
    groups = {}
    for item in gathered.items:
        groups.setdefault((item.alpha, item.phi), []).append(item)
    items, short = [], []
    for (alpha, phi), runs in sorted(groups.items()):
        if len(runs) < 2:
            short.append(f"alpha {alpha:g} phi {phi:g}")
            continue
        L = np.log([r.gammadot for r in runs])
        y = np.log([r.value for r in runs])
        s = np.array([r.err / r.value for r in runs])
        coef, cov, _ = _weighted_polyfit(L - L.mean(), y, s, 1)
        rates = tuple(sorted(r.gammadot for r in runs))
        items.append(Item(float(coef[1]), float(np.sqrt(cov[1, 1])), alpha, phi,
                          N=runs[0].N, rates=rates))
    if short and not items:
        gathered.problems.append("fewer than 2 shear rates at " + ", ".join(short))
    return Gathered(items, gathered.problems, gathered.outside)


def gather(data, values, needs):
    """Our numbers for a check's ``values`` (see study.yaml)."""
    if "ratio" in values:
        return _ratio(data, values, needs)
    if "exponent" in values:
        return _exponent(data, values, needs)
    return _single(data, values, needs)


# ---- the tests


def _num(v):
    return f"{v:.4g}" if np.isfinite(v) else "nan"


def _err(e):
    return f"{e:.2g}" if np.isfinite(e) else ""


def _worst(items, study):
    """The item farthest from ``study`` in units of its tolerance."""
    return max(items, key=lambda i: abs(i.value - study) / max(tolerance(study, i.err),
                                                                 1e-300))


def _of(items, what):
    text = f" ({len(items)} values, {what})" if len(items) > 1 else ""
    return text


def _test_equal(check, items):
    s = check.study
    worst = _worst(items, s)
    ok = all(agrees(i.value, i.err, s) for i in items)
    how = (f"|{_num(worst.value)} - {_num(s)}| = {abs(worst.value - s):.2g} "
           f"{'<=' if agrees(worst.value, worst.err, s) else '>'} "
           f"2 err + 5% = {tolerance(s, worst.err):.2g}")
    if len(items) > 1:
        how += f"; worst of {len(items)} at {worst.where()}"
    elif np.isfinite(worst.gammadot) or np.isfinite(worst.phi):
        how += f" at {worst.where()}"
    return ok, _num(worst.value), _err(worst.err), how


def _bound_ok(item, bound, above, margin):
    if margin == "significant":
        e = item.err if np.isfinite(item.err) else 0.0
        return item.value - SIGMAS * e > bound if above else item.value + SIGMAS * e < bound
    t = tolerance(bound, item.err)
    return item.value >= bound - t if above else item.value <= bound + t


def _test_bound(check, items, above):
    bound = check.study
    worst = min(items, key=lambda i: i.value) if above else max(items, key=lambda i: i.value)
    ok = all(_bound_ok(i, bound, above, check.margin) for i in items)
    rule = "by more than 2 err" if check.margin == "significant" else "within 2 err + 5%"
    sign = ">" if above else "<"
    which = f" ({'smallest' if above else 'largest'} of {len(items)})" if len(items) > 1 \
        else ""
    how = (f"{_num(worst.value)} +- {_err(worst.err) or '?'} at {worst.where()}{which}; "
           f"needs {sign} {_num(bound)} ({rule}): {'yes' if ok else 'no'}")
    return ok, _num(worst.value), _err(worst.err), how


def _test_within(check, items):
    lo, hi = check.study
    ok = all(i.value >= lo - tolerance(lo, i.err) and i.value <= hi + tolerance(hi, i.err)
             for i in items)
    low = min(items, key=lambda i: i.value)
    high = max(items, key=lambda i: i.value)
    errs = [i.err for i in items if np.isfinite(i.err)]
    how = (f"{len(items)} values from {_num(low.value)} ({low.where()}) to "
           f"{_num(high.value)} ({high.where()}), range {_num(lo)}..{_num(hi)} within "
           "2 err + 5%")
    ours = _num(low.value) if len(items) == 1 else f"{_num(low.value)}..{_num(high.value)}"
    return ok, ours, _err(max(errs)) if errs else "", how


def _x(item, axis):
    if axis == "alpha":
        return item.alpha
    if axis == "phi":
        return item.phi
    return math.log10(item.gammadot)


def _axis_name(axis):
    return {"alpha": "alpha", "phi": "phi", "log_rate": "log10 gammadot"}[axis]


def _window_problem(check, xs):
    """Why the grid ``xs`` cannot place an extremum or a break in the
    window (None if it can)."""
    lo, hi = check.study
    name = _axis_name(check.x)
    have = ", ".join(f"{x:g}" for x in xs)
    if not any(lo - 1e-9 <= x <= hi + 1e-9 for x in xs):
        return f"no {name} in {lo:g}..{hi:g} (ours: {have})"
    if not any(x < lo - 1e-9 for x in xs) or not any(x > hi + 1e-9 for x in xs):
        return f"needs {name} below {lo:g} and above {hi:g} (ours: {have})"
    return None


def _test_extremum(check, items, peak):
    items = sorted(items, key=lambda i: _x(i, check.x))
    xs = [_x(i, check.x) for i in items]
    lo, hi = check.study
    name = _axis_name(check.x)
    if len(items) < 3:
        return None, "", "", f"{len(items)} values of {name}: an extremum needs 3"
    values = np.array([i.value for i in items])
    k = int(np.argmax(values) if peak else np.argmin(values))
    errs = np.nan_to_num(np.array([i.err for i in items]))
    what = "peak" if peak else "minimum"
    if k in (0, len(items) - 1):
        return (False, f"{xs[k]:g}", "",
                f"{what} at the end {name} = {xs[k]:g} of {xs[0]:g}..{xs[-1]:g} (grid "
                f"arg{'max' if peak else 'min'}): no interior {what}")
    sig = [abs(values[k] - values[j]) / max(math.hypot(errs[k], errs[j]), 1e-300)
           for j in (0, len(items) - 1)]
    inside = lo - 1e-9 <= xs[k] <= hi + 1e-9
    stands = min(sig) > SIGMAS
    how = (f"{what} at {name} = {xs[k]:g} of {xs[0]:g}..{xs[-1]:g} (grid arg"
           f"{'max' if peak else 'min'}; study {check.at:g}, window {lo:g}..{hi:g}); "
           f"stands out from the ends by {sig[0]:.1f} and {sig[1]:.1f} err")
    return inside and stands, f"{xs[k]:g}", "", how


def _test_kink(check, items):
    items = sorted(items, key=lambda i: _x(i, check.x))
    x = np.array([_x(i, check.x) for i in items])
    y = np.array([i.value for i in items])
    s = np.array([i.err for i in items])
    name = _axis_name(check.x)
    if not (np.all(np.isfinite(s)) and np.all(s > 0)):
        return None, "", "", "a break fit needs the error of every value"
    candidates = [k for k in range(2, len(x) - 2)]
    problem = _window_problem(check, list(x))
    if not candidates:
        return None, "", "", f"{len(x)} values of {name}: a break needs 2 on each side"
    lo, hi = check.study
    if problem or not any(lo - 1e-9 <= x[k] <= hi + 1e-9 for k in candidates):
        return None, "", "", problem or (f"no {name} in {lo:g}..{hi:g} with 2 values on "
                                         "each side")
    best = None
    for k in candidates:
        X = np.stack([np.ones_like(x), x - x[k], np.clip(x - x[k], 0, None)], axis=1)
        coef, cov, chi2 = _weighted_fit(X, y, s)
        if best is None or chi2 < best[0]:
            best = (chi2, k, coef, cov)
    chi2, k, coef, cov = best
    change, change_err = coef[2], math.sqrt(max(cov[2, 2], 0.0))
    inside = lo - 1e-9 <= x[k] <= hi + 1e-9
    stands = abs(change) > SIGMAS * change_err
    how = (f"two-line fit breaks at {name} = {x[k]:g} of {x[0]:g}..{x[-1]:g} (least chi2 "
           f"{chi2:.3g} over the grid; study {check.at:g}, window {lo:g}..{hi:g}); slope "
           f"{coef[1]:.3g} then {coef[1] + coef[2]:.3g}, change {change:.3g} +- "
           f"{change_err:.2g}")
    return inside and stands, f"{x[k]:g}", "", how


def _test_slope(check, items):
    x = np.array([_x(i, check.x) for i in items])
    y = np.array([i.value for i in items])
    s = np.array([i.err for i in items])
    name = _axis_name(check.x)
    if np.unique(x).size < 2:
        return None, "", "", f"a slope needs 2 values of {name}, ours: " + \
            ", ".join(f"{v:g}" for v in np.unique(x))
    if not (np.all(np.isfinite(s)) and np.all(s > 0)):
        return None, "", "", "a slope needs the error of every value"
    coef, cov, _ = _weighted_polyfit(x - x.mean(), y, s, 1)
    slope, err = float(coef[1]), float(math.sqrt(cov[1, 1]))
    ok = slope + SIGMAS * err < 0 if check.study == "negative" else slope - SIGMAS * err > 0
    how = (f"weighted line over {name} = {x.min():g}..{x.max():g} ({len(x)} values): slope "
           f"{slope:.3g} +- {err:.2g}, {check.study} by more than 2 err: "
           f"{'yes' if ok else 'no'}")
    return ok, _num(slope), _err(err), how


def apply_test(check, items):
    """``(ok or None if it cannot be decided, ours, ours_err, how)``."""
    if check.test == "equal":
        return _test_equal(check, items)
    if check.test in ("above", "below"):
        return _test_bound(check, items, above=check.test == "above")
    if check.test == "within":
        return _test_within(check, items)
    if check.test in ("peak", "trough"):
        result = _test_extremum(check, items, peak=check.test == "peak")
        if result[0] is not None:
            problem = _window_problem(check, sorted({_x(i, check.x) for i in items}))
            if problem:
                return (None,) + result[1:3] + (f"{result[3]}; {problem}",)
        return result
    if check.test == "kink":
        return _test_kink(check, items)
    return _test_slope(check, items)


def _regime_problems(check, gathered):
    """Why the rates behind the check's numbers do not reach its regime
    (short facts; the check's ``why`` is added once by the caller)."""
    needs, items = check.needs, gathered.items
    rates = [g for i in items for g in i.rates]
    problems = []
    if "lowest_rate_max" in needs:
        if not rates:
            if all(i.configured for i in items):
                problems.append("configured values only (inputs): nothing determined from "
                                "our runs")
        elif min(rates) > needs["lowest_rate_max"] * (1 + 1e-9):
            problems.append(f"lowest rate {_fmt_rate(min(rates))} > "
                            f"{_fmt_rate(needs['lowest_rate_max'])}")
    if gathered.outside and not problems:
        problems.append(f"no run at or below {_fmt_rate(needs['max_rate'])} (ours: "
                        f"{rate_range(rates)})")
    if "highest_rate_min" in needs and rates and \
            max(rates) < needs["highest_rate_min"] * (1 - 1e-9):
        problems.append(f"highest rate {_fmt_rate(max(rates))} < "
                        f"{_fmt_rate(needs['highest_rate_min'])}")
    if problems and needs.get("why"):
        problems[-1] += f" ({needs['why']})"
    return problems


def study_text(check):
    if check.test in ("peak", "trough", "kink"):
        lo, hi = check.study
        return f"{check.at:g} ({lo:g}..{hi:g})"
    if check.test == "within":
        return f"{check.study[0]:g}..{check.study[1]:g}"
    if check.test == "slope":
        return check.study
    prefix = {"above": "> ", "below": "< "}.get(check.test, "")
    return f"{prefix}{check.study:g}"


def evaluate(data, check):
    """The Outcome of one check on our data."""
    gathered = gather(data, check.values, check.needs)
    items = gathered.items
    problems = list(gathered.problems) + [i.problem for i in items if i.problem]
    ours, err, how = "", "", ""
    verdict = None
    if items:
        problems += _regime_problems(check, gathered)
        usable = [i for i in items if not i.problem] or items
        verdict, ours, err, how = apply_test(check, usable)
        if verdict is None:
            problems.append(how)
            how = ""
        if all(i.configured for i in items):
            how += " (configured: the value the runs used, an input)"
    rates = tuple(sorted({g for i in items for g in i.rates}))
    Ns = tuple(sorted({i.N for i in items if i.N}))
    if problems:
        return Outcome("not-comparable", ours, err, how,
                       "; ".join(dict.fromkeys(p for p in problems if p)), rates, Ns)
    return Outcome("agrees" if verdict else "differs", ours, err, how, "", rates, Ns)


def _note(outcome):
    if outcome.verdict != "not-comparable":
        return outcome.how
    return f"not comparable: {outcome.reasons}" + \
        (f". Ours: {outcome.how}" if outcome.how else "")


def compare_row(data, row):
    """One row of the table (a dict of COLUMNS)."""
    outcomes = [evaluate(data, check) for check in row.checks]
    verdicts = [o.verdict for o in outcomes]
    if "differs" in verdicts:
        verdict = "differs"
    elif "not-comparable" in verdicts:
        verdict = "not-comparable"
    else:
        verdict = "agrees"
    if row.kind == "trend" and verdict != "not-comparable":
        verdict = f"trend-{verdict}"
    if len(outcomes) == 1:
        note = _note(outcomes[0])
    else:
        note = NOTE_SEPARATOR.join(
            f"{c.label}: " + (f"{o.verdict}, {o.how}" if o.verdict != "not-comparable"
                              else _note(o))
            for c, o in zip(row.checks, outcomes))
    return {
        "id": row.id,
        "quantity": row.quantity,
        "where": row.where,
        "study": "; ".join(study_text(c) for c in row.checks),
        "ours": "; ".join(o.ours for o in outcomes),
        "ours_err": "; ".join(o.ours_err for o in outcomes),
        "gammadot_range": rate_range(g for o in outcomes for g in o.rates),
        "N": ", ".join(str(n) for n in sorted({n for o in outcomes for n in o.Ns})),
        "verdict": verdict,
        "note": note,
    }


def compare(study, data):
    """The comparison table of ``data`` (a Datasets) with ``study``: a list of
    rows (dicts of COLUMNS), one per entry of the study, in its order."""
    return [compare_row(data, row) for row in study.rows]


def write_csv(rows, path):
    import csv

    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


def _cell(text):
    lines = str(text).replace("\n", " ").split(NOTE_SEPARATOR)
    return "<br>".join(line.replace("|", "\\|") for line in lines)


def markdown(rows, scale, study, data_rates=(), N=None, inputs=()):
    counts = {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}
    lo, hi = study.rates
    ours = f"our rates {rate_range(data_rates)}" if len(data_rates) else "no runs"
    lines = [
        f"# Comparison with the study: scale `{scale}`",
        "",
        f"Each row is one number (S) or trend (A) the study reports (it ran "
        f"{lo:.0e} <= gammadot <= {hi:.0e} at N = {study.N}; here {ours}"
        f"{f', N = {N}' if N else ''}). A number agrees when |ours - study| <= "
        f"2 ours_err + 5 % of |study|; bounds and ranges use that tolerance on each bound, "
        f"and statements that something is larger or smaller need ours beyond the bound "
        f"by more than 2 ours_err. A trend (a peak, a break, a slope) is tested from our "
        f"data and must stand out by more than two errors. A row agrees only when all its "
        f"checks do, and differs when one differs. `not-comparable` means our data cannot "
        f"test the row: the runs are missing, the regime it needs is not reached (the "
        f"lowest shear rate behind our number is above the row's threshold, or no run lies "
        f"inside the study's range) or a fit behind it did not converge; the note says "
        f"which, and `ours` is shown where it exists. Verdicts: " +
        ", ".join(f"{counts[v]} {v}" for v in VERDICTS if counts[v]) + ".",
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[c]) for c in COLUMNS) + " |")
    if inputs:
        lines += ["", "Inputs: " + ", ".join(f"`{p}`" for p in inputs) + "."]
    return "\n".join(lines) + "\n"
