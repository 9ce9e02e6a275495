"""Our results against the study's: one row per entry of ``study.yaml``.

Every number of ours is read from the pipeline's datasets through
``analysis.datasets`` (the reader the figures use too): ``runs.nc`` (runs
picked by scene), ``extrapolations.nc`` (the fits ``Q = Q0 + a gammadot^b``)
and ``phi_J.nc``. The study's values and the test of each row come from
``analysis/study.yaml`` (``analysis.study``); nothing else is typed in.

**Verdicts of a check.** ``agrees`` / ``differs`` where the test ran and
its result is significant, ``inconclusive`` where it ran but shows nothing
either way (a peak, a break, a slope or a bound within the noise, or a
value whose error is missing), ``not-comparable`` where our data cannot
test it (runs missing, the regime not reached, a fit that does not stand
for its ``gammadot -> 0`` value), ``input`` where our number is a value we
configured (nothing to compare).

**Tolerance of a number.** ``|ours - study| <= 2 ours_err + max(0.05
|study|, unit / 2)``, ``unit`` that of the study's last printed digit (0.04
carries 0.005). Nothing closer than the tolerance without the error agrees
whatever the error; beyond it, a missing error leaves the check
``inconclusive``, never agreeing. Bounds use the relative rule (or, with
``margin: significant``, need ours beyond the bound by more than 2 errors,
and differ only when it is beyond the other side by as much).

**A row** differs when a check differs; else it is not comparable when a
check is; else inconclusive when a check is; else it agrees (a trend row
``trend-agrees`` / ``trend-differs``); a row of ``input`` checks only is
``input``, outside the tally. See docs/comparison.md.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from . import datasets
from .datasets import rate_range, rate_text
from .lsq import weighted_least_squares, weighted_polyfit
from .study import RELATIVE

COLUMNS = ("id", "quantity", "where", "study", "ours", "ours_err", "ours_at",
           "gammadot_range", "N", "verdict", "note")
VERDICTS = ("agrees", "differs", "trend-agrees", "trend-differs", "inconclusive",
            "not-comparable", "input")
#: Errors of ours in the agreement rule and in every significance test.
SIGMAS = 2.0
#: Between the notes of a row's checks (a line break in the Markdown table).
NOTE_SEPARATOR = " || "
#: Our number where none exists.
NONE = "—"

AGREES, DIFFERS, INCONCLUSIVE = "agrees", "differs", "inconclusive"
NOT_COMPARABLE, INPUT = "not-comparable", "input"


class CompareError(ValueError):
    """An input of the comparison is malformed (one line naming it)."""


def margin(study, unit=0.0, relative=RELATIVE):
    """The study's own tolerance: ``max(0.05 |study|, unit / 2)`` (``relative``
    in place of 0.05 where a check says so)."""
    return max(relative * abs(float(study)), 0.5 * float(unit))


def tolerance(study, err, unit=0.0, relative=RELATIVE):
    """``2 err + max(0.05 |study|, unit / 2)``; nan where the error is."""
    return SIGMAS * float(err) + margin(study, unit, relative)


def judge_equal(ours, err, study, unit=0.0, relative=RELATIVE):
    """``agrees``, ``differs`` or ``inconclusive`` (beyond the study's own
    tolerance with no error to decide)."""
    distance = abs(float(ours) - float(study))
    if distance <= margin(study, unit, relative):
        return AGREES
    if not np.isfinite(err):
        return INCONCLUSIVE
    return AGREES if distance <= tolerance(study, err, unit, relative) else DIFFERS


def agrees(ours, err, study, unit=0.0, relative=RELATIVE):
    """The agreement rule for one number (``judge_equal`` says agrees)."""
    return judge_equal(ours, err, study, unit, relative) == AGREES


def _significant(value, err, bound, above):
    """``agrees`` when ``value`` is beyond ``bound`` (above or below it) by
    more than 2 err, ``differs`` when it is on the other side by as much,
    else ``inconclusive`` (also with no error)."""
    if not np.isfinite(err):
        return INCONCLUSIVE
    beyond = (value - bound) if above else (bound - value)
    if beyond > SIGMAS * err:
        return AGREES
    return DIFFERS if -beyond > SIGMAS * err else INCONCLUSIVE


def combined(verdicts):
    """Of several values that must all hold: differs when one differs, else
    inconclusive when one is, else agrees."""
    verdicts = list(verdicts)
    if DIFFERS in verdicts:
        return DIFFERS
    return INCONCLUSIVE if INCONCLUSIVE in verdicts else AGREES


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
    problem: str = ""  # why it cannot be used (a fit that does not stand for Q0)
    configured: bool = False
    text: str = ""  # where it comes from, if not one scene (a ratio)
    group: str = ""  # the same without the rate (a ratio's scenes)
    #: whether its error is flagged reliable (docs/errors.md): a run's
    #: ``<name>_reliable``; a fit's points all reliable; a ratio's both sides
    reliable: bool = True

    def key(self, name):
        return round(float(getattr(self, name)), 9)

    def run(self):
        return tuple(self.key(k) for k in ("alpha", "phi", "gammadot", "mu")) + (self.N,)

    def scene(self):
        """Its runs' scene without the rate: the group whose rates the regime
        gate tests."""
        return (self.group,) if self.group else \
            tuple(self.key(k) for k in ("alpha", "phi", "mu")) + (self.N,)

    def where(self, rate=True):
        if self.text:
            return self.text if rate else self.group
        parts = [f"alpha {self.alpha:g}"]
        if np.isfinite(self.phi):
            parts.append(f"phi {self.phi:g}")
        if rate and np.isfinite(self.gammadot):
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
class Result:
    """What a test found: ``verdict`` (agrees, differs, inconclusive; None
    where our data cannot place it), our number and its error as text, how."""

    verdict: object
    ours: str
    ours_err: str
    how: str


@dataclass
class Outcome:
    """A check's result: one of the check verdicts, with our number."""

    verdict: str
    ours: str
    ours_err: str
    how: str  # how the test went (on our numbers, comparable or not)
    reasons: str = ""  # why it is not comparable
    rates: tuple = ()
    Ns: tuple = ()
    at: str = ""  # where our numbers come from


# ---- the datasets


class Datasets(datasets.Datasets):
    """runs.nc, extrapolations.nc and phi_J.nc (``analysis.datasets``),
    checked for the layout the comparison reads; ``names`` (their paths) go
    into the error messages."""

    def __init__(self, runs, extrapolations, phi_J,
                 names=("runs file", "extrapolations file", "phi_J file")):
        missing = [k for k in ("alpha", "phi", "gammadot", "mu", "N")
                   if k not in runs.variables]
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
        super().__init__(runs, extrapolations, phi_J)

    def alphas(self, spec, source):
        """The aspect ratios a selection names."""
        alpha = spec.get("alpha", "all")
        if alpha in ("all", "ellipsoids"):
            pool = self.phi_J["alpha"].values if source == "phi_J" \
                else self.runs["alpha"].values
            values = sorted(float(a) for a in np.unique(pool))
            if alpha == "ellipsoids":
                values = [a for a in values if a > 1 + datasets.ALPHA_ATOL]
        else:
            values = [float(a) for a in (alpha if isinstance(alpha, list) else [alpha])]
        lo, hi = spec.get("alpha_min", -math.inf), spec.get("alpha_max", math.inf)
        return [a for a in values if lo - 1e-9 <= a <= hi + 1e-9]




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
            phi = data.phi_J_of(alpha)
            if phi is None:
                problems.append(f"no phi_J for alpha {alpha:g}")
                continue
        if phi not in (None, "lowest"):
            scene["phi"] = float(phi)
        runs = data.select(**scene)
        err_name = f"{variable}_err"
        flag_name = f"{variable}_reliable"
        for k in range(runs.sizes["run"]):
            value = float(runs[variable].values[k])
            err = float(runs[err_name].values[k]) if err_name in runs else math.nan
            reliable = bool(runs[flag_name].values[k] >= 0.5) if flag_name in runs else True
            run_phi = float(runs["phi"].values[k])
            if not np.isfinite(value) or not _phi_ok(run_phi, spec):
                continue
            g = float(runs["gammadot"].values[k])
            items.append(Item(sign * value, err, alpha, run_phi, g, mu, N, (g,),
                              reliable=reliable))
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


def _extrapolated_items(data, spec):
    variable, sign = spec["variable"], float(spec.get("sign", 1))
    mu, N = float(spec.get("mu", math.inf)), int(spec.get("N", data.N))
    name = f"{variable}_0"
    if name not in data.extrapolations:
        return Gathered([], [f"extrapolations.nc has no {name} (no fit of {variable})"])
    items, problems = [], []
    for alpha in data.alphas(spec, "extrapolated"):
        phi = spec.get("phi")
        phi = data.phi_J_of(alpha) if phi == "phi_J" else float(phi)
        if phi is None:
            problems.append(f"no phi_J for alpha {alpha:g}")
            continue
        fit = data.fit(variable, alpha, phi, mu, N)
        if fit is None:
            rates = data.rates_of(variable, alpha, phi, mu, N)
            problems.append(f"no fit of {variable} at alpha {alpha:g}, phi {phi:g} "
                            f"({len(rates)} rates, a fit needs 4)")
            continue
        items.append(Item(sign * fit.Q0, fit.Q0_err, alpha, phi, math.nan, mu, N, fit.rates,
                          fit.problem, reliable=not fit.unreliable))
    if not items and not problems:
        problems.append(f"no aspect ratio selected for {variable}")
    return Gathered(items, problems)


def _phi_J_items(data, spec):
    field_name = spec.get("field", "phi_J")
    items, problems = [], []
    for alpha in data.alphas(spec, "phi_J"):
        entry = data.phi_J_entry(alpha)
        if entry is None:
            problems.append(f"no phi_J for alpha {alpha:g}")
            continue
        if entry.configured and spec.get("configured", True) is False:
            continue
        value = entry.used if field_name == "phi_J_used" else entry.value
        items.append(Item(value, entry.err, alpha, N=0 if entry.configured else data.N,
                          rates=entry.rates, configured=entry.configured))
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


def _ratio_text(a, b, rate=True):
    """Where a ratio comes from: shared values once, others as a/b."""
    parts = []
    for name, fmt in (("alpha", "g"), ("phi", "g"), ("gammadot", ".0e"), ("mu", "g")):
        if name == "gammadot" and not rate:
            continue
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
    index = {}
    for b in lists[1]:  # one denominator per key: several (a lowest phi per alpha) clash
        index.setdefault(tuple(b.key(k) for k in pair), b)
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
                          text=_ratio_text(a, b), group=_ratio_text(a, b, rate=False),
                          reliable=a.reliable and b.reliable))
    if not items and lists[0] and lists[1]:
        problems.append("no pair of distinct runs for the ratio (numerator and denominator "
                        "are the same run, or share no " + (", ".join(pair) or "run") + ")")
    return Gathered(items, problems, outside)


def _exponent(data, spec, needs):
    """The local exponent ``d ln Q / d ln gammadot`` at each (alpha, phi): a
    weighted line through ln Q against ln gammadot (unweighted, with no
    error, where an error is missing)."""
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
        known = bool(np.all(np.isfinite(s)) and np.all(s > 0))
        coef, cov, _ = weighted_polyfit(L - L.mean(), y, s if known else np.ones_like(y), 1)
        rates = tuple(sorted(r.gammadot for r in runs))
        items.append(Item(float(coef[1]), float(np.sqrt(cov[1, 1])) if known else math.nan,
                          alpha, phi, N=runs[0].N, rates=rates))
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


def _pm(item):
    return f"{_num(item.value)} +- {_err(item.err) or '?'}"


def _at(items, worst):
    """Where the value shown stands, for the note."""
    if len(items) > 1:
        return f"; worst of {len(items)} at {worst.where()}"
    return f" at {worst.where()}" if np.isfinite(worst.gammadot) or \
        np.isfinite(worst.phi) else ""


def _rule(check, value):
    """The study's own tolerance of a check at ``value``, in words."""
    if 0.5 * check.unit > check.relative * abs(value):
        return f"half its last digit {check.unit:g}"
    return f"{100 * check.relative:g}%"


def _test_equal(check, items):
    s, unit, relative = check.study, check.unit, check.relative

    def distance(i):
        return abs(i.value - s) / max(tolerance(s, np.nan_to_num(i.err), unit, relative),
                                      1e-300)

    worst = max(items, key=distance)
    verdicts = [judge_equal(i.value, i.err, s, unit, relative) for i in items]
    rule = f"2 err + {_rule(check, s)}"
    tol = tolerance(s, worst.err, unit, relative)
    how = (f"|{_num(worst.value)} - {_num(s)}| = {abs(worst.value - s):.2g} "
           + (f"{'<=' if abs(worst.value - s) <= tol else '>'} {rule} = {tol:.2g}"
              if np.isfinite(tol) else
              f"vs {rule} = {margin(s, unit, relative):.2g} with no error"))
    return Result(combined(verdicts), _num(worst.value), _err(worst.err),
                  how + _at(items, worst))


def _test_departs(check, items):
    """Some value departs from ``study`` beyond its tolerance (agrees);
    every value is within the tolerance by more than 2 errors (differs);
    else inconclusive."""
    s = check.study
    m = margin(s, check.unit, check.relative)
    departs = [i for i in items if np.isfinite(i.err) and abs(i.value - s) - SIGMAS * i.err > m]
    same = [i for i in items if np.isfinite(i.err) and abs(i.value - s) + SIGMAS * i.err <= m]
    verdict = AGREES if departs else (DIFFERS if len(same) == len(items) else INCONCLUSIVE)
    shown = max(departs or items, key=lambda i: abs(i.value - s) - SIGMAS * np.nan_to_num(i.err))
    how = (f"{len(departs)} of {len(items)} values depart from {_num(s)} by more than "
           f"{_rule(check, s)} + 2 err (largest {_pm(shown)} at {shown.where()}); "
           f"{len(same)} within it "
           "by more than 2 err")
    return Result(verdict, _num(shown.value), _err(shown.err), how)


def _bound_verdict(item, bound, above, significant, relative):
    if significant:
        return _significant(item.value, item.err, bound, above)
    m = margin(bound, 0.0, relative)
    beyond = (item.value - bound) if above else (bound - item.value)
    if beyond >= -m:
        return AGREES
    if not np.isfinite(item.err):
        return INCONCLUSIVE
    return AGREES if beyond >= -(m + SIGMAS * item.err) else DIFFERS


def _test_bound(check, items, above):
    bound = check.study
    worst = min(items, key=lambda i: i.value) if above else max(items, key=lambda i: i.value)
    significant = check.margin == "significant"
    verdict = combined(_bound_verdict(i, bound, above, significant, check.relative)
                       for i in items)
    rule = "by more than 2 err" if significant else f"within 2 err + {_rule(check, bound)}"
    which = f" ({'smallest' if above else 'largest'} of {len(items)})" if len(items) > 1 \
        else ""
    how = (f"{_pm(worst)} at {worst.where()}{which}; needs {'>' if above else '<'} "
           f"{_num(bound)} ({rule}): {verdict}")
    return Result(verdict, _num(worst.value), _err(worst.err), how)


def _within_verdict(item, check):
    lo, hi = check.study
    if check.margin == "significant":
        return combined([_significant(item.value, item.err, lo, True),
                         _significant(item.value, item.err, hi, False)])
    low, high = (margin(v, check.unit, check.relative) for v in (lo, hi))
    if lo - low <= item.value <= hi + high:
        return AGREES
    if not np.isfinite(item.err):
        return INCONCLUSIVE
    e = SIGMAS * item.err
    return AGREES if lo - low - e <= item.value <= hi + high + e else DIFFERS


def _test_within(check, items):
    lo, hi = check.study
    significant = check.margin == "significant"
    verdict = combined(_within_verdict(i, check) for i in items)
    low = min(items, key=lambda i: i.value)
    high = max(items, key=lambda i: i.value)
    errs = [i.err for i in items if np.isfinite(i.err)]
    rule = "inside by more than 2 err" if significant else "within 2 err + tolerance"
    if len(items) == 1:
        how = f"{_pm(low)} at {low.where()}, range {_num(lo)}..{_num(hi)} ({rule})"
    else:
        how = (f"{len(items)} values from {_num(low.value)} ({low.where()}) to "
               f"{_num(high.value)} ({high.where()}), range {_num(lo)}..{_num(hi)} ({rule})")
    ours = _num(low.value) if len(items) == 1 else f"{_num(low.value)}..{_num(high.value)}"
    return Result(verdict, ours, _err(max(errs)) if errs else "", how)


def _x(item, axis):
    if axis == "alpha":
        return item.alpha
    if axis == "phi":
        return item.phi
    return math.log10(item.gammadot)


def _axis_name(axis):
    return {"alpha": "alpha", "phi": "phi", "log_rate": "log10 gammadot"}[axis]


def _inside(check, x):
    lo, hi = check.study
    return lo - 1e-9 <= x <= hi + 1e-9


def _window_problem(check, xs):
    """Why the grid ``xs`` cannot place an extremum or a break in the
    window (None if it can)."""
    lo, hi = check.study
    name = _axis_name(check.x)
    have = ", ".join(f"{x:g}" for x in xs)
    if not any(_inside(check, x) for x in xs):
        return f"no {name} in {lo:g}..{hi:g} (ours: {have})"
    if not any(x < lo - 1e-9 for x in xs) or not any(x > hi + 1e-9 for x in xs):
        return f"needs {name} below {lo:g} and above {hi:g} (ours: {have})"
    return None


def _errors_known(items):
    s = np.array([i.err for i in items])
    return bool(np.all(np.isfinite(s)) and np.all(s > 0))


def _test_extremum(check, items, peak):
    """The grid's extremum in the window and standing out from both ends by
    more than 2 combined errors: agrees; outside the window and beyond every
    value inside it by as much: differs; else inconclusive."""
    items = sorted(items, key=lambda i: _x(i, check.x))
    xs = [_x(i, check.x) for i in items]
    lo, hi = check.study
    name, what = _axis_name(check.x), "peak" if peak else "minimum"
    problem = _window_problem(check, xs)
    if problem:
        return Result(None, "", "", problem)
    y = np.array([i.value for i in items]) * (1 if peak else -1)
    e = np.array([i.err for i in items])
    k = int(np.argmax(y))

    def sig(j):
        return (y[k] - y[j]) / max(math.hypot(e[k], e[j]), 1e-300)

    where = (f"{what} at {name} = {xs[k]:g} of {xs[0]:g}..{xs[-1]:g} (grid "
             f"arg{'max' if peak else 'min'}; study {check.at:g}, window {lo:g}..{hi:g})")
    if not _errors_known(items):
        return Result(INCONCLUSIVE, f"{xs[k]:g}", "",
                      f"{where}; its significance needs the error of every value")
    if _inside(check, xs[k]):
        ends = [sig(0), sig(len(items) - 1)]
        verdict = AGREES if min(ends) > SIGMAS else INCONCLUSIVE
        how = f"{where}; stands out from the ends by {ends[0]:.1f} and {ends[1]:.1f} err"
    else:
        inner = [j for j, x in enumerate(xs) if _inside(check, x)]
        best = max(inner, key=lambda j: y[j])
        verdict = DIFFERS if sig(best) > SIGMAS else INCONCLUSIVE
        how = (f"{where}; beyond the {'largest' if peak else 'smallest'} value in the "
               f"window ({name} = {xs[best]:g}) by {sig(best):.1f} err")
    return Result(verdict, f"{xs[k]:g}", "", how)


def _two_lines(x, y, s, k):
    """Continuous two-line fit breaking at ``x[k]``: (chi2, slope, change,
    change_err)."""
    X = np.stack([np.ones_like(x), x - x[k], np.clip(x - x[k], 0, None)], axis=1)
    coef, cov, chi2 = weighted_least_squares(X, y, s)
    return chi2, coef[1], coef[2], math.sqrt(max(cov[2, 2], 0.0))


def _test_kink(check, items):
    """A continuous two-line fit, the break at each grid value with at least
    two values on each side, the one of least chi2 kept: in the window with
    a change of slope beyond 2 errors, agrees; outside it, with a
    significant change and a chi2 better than the best break in the window
    by more than 2^2, differs; else inconclusive."""
    items = sorted(items, key=lambda i: _x(i, check.x))
    x = np.array([_x(i, check.x) for i in items])
    y = np.array([i.value for i in items])
    s = np.array([i.err for i in items])
    name = _axis_name(check.x)
    lo, hi = check.study
    candidates = list(range(2, len(x) - 2))
    if not candidates:
        return Result(None, "", "", f"{len(x)} values of {name}: a break needs 2 on each "
                                    "side")
    problem = _window_problem(check, list(x))
    inner = [k for k in candidates if _inside(check, x[k])]
    if problem or not inner:
        return Result(None, "", "", problem or f"no {name} in {lo:g}..{hi:g} with 2 values "
                                               "on each side")
    if not _errors_known(items):
        return Result(INCONCLUSIVE, "", "", "a break fit needs the error of every value")
    fits = {k: _two_lines(x, y, s, k) for k in candidates}
    k = min(candidates, key=lambda j: fits[j][0])
    chi2, slope, change, change_err = fits[k]
    significant = abs(change) > SIGMAS * change_err
    how = (f"two-line fit breaks at {name} = {x[k]:g} of {x[0]:g}..{x[-1]:g} (least chi2 "
           f"{chi2:.3g} over the grid; study {check.at:g}, window {lo:g}..{hi:g}); slope "
           f"{slope:.3g} then {slope + change:.3g}, change {change:.3g} +- {change_err:.2g}")
    if k in inner:
        verdict = AGREES if significant else INCONCLUSIVE
    else:
        k_in = min(inner, key=lambda j: fits[j][0])
        worse = fits[k_in][0] - chi2
        verdict = DIFFERS if significant and worse > SIGMAS ** 2 else INCONCLUSIVE
        how += f"; the best break in the window ({name} = {x[k_in]:g}) has chi2 +{worse:.3g}"
    return Result(verdict, f"{x[k]:g}", "", how)


def _test_slope(check, items):
    """A weighted line: its slope of the stated sign by more than 2 errors
    agrees, of the other sign by as much differs, else inconclusive."""
    x = np.array([_x(i, check.x) for i in items])
    y = np.array([i.value for i in items])
    s = np.array([i.err for i in items])
    name = _axis_name(check.x)
    if np.unique(x).size < 2:
        return Result(None, "", "", f"a slope needs 2 values of {name}, ours: " +
                      ", ".join(f"{v:g}" for v in np.unique(x)))
    if not _errors_known(items):
        return Result(INCONCLUSIVE, "", "", "a slope's significance needs the error of "
                                            "every value")
    coef, cov, _ = weighted_polyfit(x - x.mean(), y, s, 1)
    slope, err = float(coef[1]), float(math.sqrt(cov[1, 1]))
    verdict = _significant(slope, err, 0.0, above=check.study == "positive")
    how = (f"weighted line over {name} = {x.min():g}..{x.max():g} ({len(x)} values): slope "
           f"{slope:.3g} +- {err:.2g}; {check.study} by more than 2 err: {verdict}")
    return Result(verdict, _num(slope), _err(err), how)


def apply_test(check, items):
    """The :class:`Result` of ``check`` on ``items``."""
    if check.test == "equal":
        return _test_equal(check, items)
    if check.test == "departs":
        return _test_departs(check, items)
    if check.test in ("above", "below"):
        return _test_bound(check, items, above=check.test == "above")
    if check.test == "within":
        return _test_within(check, items)
    if check.test in ("peak", "trough"):
        return _test_extremum(check, items, peak=check.test == "peak")
    if check.test == "kink":
        return _test_kink(check, items)
    return _test_slope(check, items)


def _group_names(items):
    """Short names of groups of runs: the parts of their scenes that vary
    (alpha for a trend in alpha, phi for one in phi)."""
    def varies(key):
        values = [getattr(i, key) for i in items]
        return all(np.isfinite(values)) and len({round(v, 9) for v in values}) > 1

    varying = next((k for k in ("alpha", "phi") if varies(k)), None)
    if varying is None or any(i.text for i in items):
        return [i.where(rate=False) for i in items]
    return [f"{varying} {getattr(i, varying):g}" for i in items]


def _regime_problems(check, gathered):
    """Why the rates behind the check's numbers do not reach its regime,
    each group of runs (one scene without its rate: one alpha of a trend,
    one fit) on its own, so that one group reaching it does not qualify
    the others (short facts; the check's ``why`` is added once)."""
    groups = {}
    for item in gathered.items:
        groups.setdefault(item.scene(), (item, []))[1].extend(item.rates)
    groups = list(groups.values())
    names = _group_names([item for item, _ in groups])
    problems = []
    for end, need in (("lowest", "lowest_rate_max"), ("highest", "highest_rate_min")):
        failing = [(name, rates) for name, (_, rates) in zip(names, groups)
                   if any(fact.startswith(end) for fact in check.unreached(rates))]
        if not failing:
            continue
        if len(groups) == 1:
            problems += [f for f in check.unreached(failing[0][1]) if f.startswith(end)]
            continue
        pick = min if end == "lowest" else max
        sign = ">" if end == "lowest" else "<"
        at = ", ".join(f"{name} ({rate_text(pick(rates))})" for name, rates in failing)
        if len(failing) == len(groups):
            at = f"all {len(groups)}: {at}" if len(groups) <= 4 else \
                f"all {len(groups)} ({names[0]} .. {names[-1]}), at best " \
                f"{rate_text(pick(g for _, rates in failing for g in rates))}"
        problems.append(f"{end} rate {sign} {rate_text(check.needs[need])} at {at}"
                        + ("" if len(failing) == len(groups)
                           else f" ({len(failing)} of {len(groups)})"))
    if gathered.outside and not problems:
        rates = [g for i in gathered.items for g in i.rates]
        problems.append(f"no run at or below {rate_text(check.needs['max_rate'])} (ours: "
                        f"{rate_range(rates)})")
    if problems and check.needs.get("why"):
        problems[-1] += f" ({check.needs['why']})"
    return problems


def study_text(check):
    """The study's side of a check as the table shows it: the number, bound,
    range, position (with its window) or sign, and the study's own words
    where they say more ("≈" kept)."""
    if check.test in ("peak", "trough", "kink"):
        lo, hi = check.study
        position, window = f"{check.at:g}", f"({lo:g}..{hi:g})"
        if check.printed and position in check.printed:
            return f"{check.printed} {window}"
        return f"{position}{f', {check.printed}' if check.printed else ''} {window}"
    if check.test == "within":
        numbers = [f"{v:g}" for v in check.study]
        text = "..".join(numbers)
    elif check.test == "slope":
        numbers, text = [], check.study
    else:
        numbers = [f"{abs(check.study):g}"]
        prefix = {"above": "> ", "below": "< ", "departs": "not "}.get(check.test, "")
        text = f"{prefix}{check.study:g}"
    if not check.printed:
        return text
    if numbers and all(n in check.printed for n in numbers):
        return check.printed
    return f"{text} ({check.printed})"


def _values_text(values, most=3):
    values = sorted(set(values))
    if len(values) <= most:
        return ", ".join(f"{v:g}" for v in values)
    return f"{values[0]:g}..{values[-1]:g} ({len(values)})"


def location(items):
    """Where our numbers come from (the aspect ratios, densities, mu)."""
    texts = list(dict.fromkeys(i.text for i in items if i.text))
    if texts:
        return texts[0] if len(texts) == 1 else f"{texts[0]} and {len(texts) - 1} more"
    parts = [f"alpha {_values_text(i.alpha for i in items)}"]
    phis = [i.phi for i in items if np.isfinite(i.phi)]
    if phis:
        parts.append(f"phi {_values_text(phis)}")
    mus = [i.mu for i in items if np.isfinite(i.mu)]
    if mus:
        parts.append(f"mu {_values_text(mus)}")
    return ", ".join(parts)


def evaluate(data, check):
    """The Outcome of one check on our data."""
    gathered = gather(data, check.values, check.needs)
    items = gathered.items
    problems = list(gathered.problems) + [i.problem for i in items if i.problem]
    rates = tuple(sorted({g for i in items for g in i.rates}))
    Ns = tuple(sorted({i.N for i in items if i.N}))
    if items and all(i.configured for i in items):
        value = items[0] if len(items) == 1 else None
        return Outcome(INPUT, _num(value.value) if value else "", "",
                       "configured: the value our runs used, an input (nothing of ours to "
                       "compare)", "", rates, Ns, location(items))
    result = Result(None, "", "", "")
    if items:
        problems += _regime_problems(check, gathered)
        usable = [i for i in items if not i.problem] or items
        result = apply_test(check, usable)
        if result.verdict is None:
            problems.append(result.how)
            result.how = ""
        else:
            result.how += unreliable_note(usable)
    at = location(items) if items else ""
    if problems:
        return Outcome(NOT_COMPARABLE, result.ours, result.ours_err, result.how,
                       "; ".join(dict.fromkeys(p for p in problems if p)), rates, Ns, at)
    return Outcome(result.verdict, result.ours, result.ours_err, result.how, "", rates, Ns,
                   at)


def unreliable_note(items):
    """The note of a test that used errors flagged unreliable
    (docs/errors.md): how many of its values; "" where none."""
    count = sum(not i.reliable for i in items if np.isfinite(i.err))
    if not count:
        return ""
    return f" [errors of {count} of {len(items)} values flagged unreliable]"


def _note(outcome):
    if outcome.verdict != NOT_COMPARABLE:
        return outcome.how
    return f"not comparable: {outcome.reasons}" + \
        (f". Ours: {outcome.how}" if outcome.how else "")


def row_verdict(verdicts, trend=False):
    """A row's verdict from its checks' (see the module docstring)."""
    tested = [v for v in verdicts if v != INPUT]
    if not tested:
        return INPUT
    for verdict in (DIFFERS, NOT_COMPARABLE, INCONCLUSIVE):
        if verdict in tested:
            break
    else:
        verdict = AGREES
    return f"trend-{verdict}" if trend and verdict in (AGREES, DIFFERS) else verdict


def ours_cell(outcome):
    """Our number as the table shows it: in parentheses where the check is
    not comparable (not a value of the study's quantity), a dash where there
    is none."""
    if not outcome.ours:
        return NONE
    return f"({outcome.ours})" if outcome.verdict == NOT_COMPARABLE else outcome.ours


def _cells(row, texts):
    """One cell for the checks of a row: each labelled where there are
    several."""
    if len(row.checks) == 1:
        return texts[0]
    return "; ".join(f"{c.label}: {t}" for c, t in zip(row.checks, texts))


def compare_row(data, row):
    """One row of the table (a dict of COLUMNS)."""
    outcomes = [evaluate(data, check) for check in row.checks]
    verdict = row_verdict([o.verdict for o in outcomes], trend=row.kind == "trend")
    if len(outcomes) == 1:
        note = _note(outcomes[0])
    else:
        note = NOTE_SEPARATOR.join(
            f"{c.label}: " + (f"{o.verdict}, {o.how}" if o.verdict != NOT_COMPARABLE
                              else _note(o))
            for c, o in zip(row.checks, outcomes))
    ats = list(dict.fromkeys(o.at for o in outcomes if o.at))
    return {
        "id": row.id,
        "quantity": row.quantity,
        "where": row.where,
        "study": _cells(row, [study_text(c) for c in row.checks]),
        "ours": _cells(row, [ours_cell(o) for o in outcomes]),
        "ours_err": _cells(row, [o.ours_err or NONE for o in outcomes]),
        "ours_at": ats[0] if len(ats) == 1 else _cells(row, [o.at or NONE for o in outcomes]),
        "gammadot_range": rate_range(g for o in outcomes for g in o.rates),
        "N": ", ".join(str(n) for n in sorted({n for o in outcomes for n in o.Ns})),
        "verdict": verdict,
        "note": note,
    }


def compare(study, data):
    """The comparison table of ``data`` (a Datasets) with ``study``: a list of
    rows (dicts of COLUMNS), one per entry of the study, in its order."""
    return [compare_row(data, row) for row in study.rows]


def counts(rows):
    """How many rows have each verdict, in the order of VERDICTS."""
    return {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}


def summary(rows):
    """The verdict counts as one line: every verdict, zeros included."""
    return ", ".join(f"{n} {v}" for v, n in counts(rows).items())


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
    lo, hi = study.rates
    ours = f"our rates {rate_range(data_rates)}" if len(data_rates) else "no runs"
    lines = [
        f"# Comparison with the study: scale `{scale}`",
        "",
        f"Each row is one number (S) or trend (A) the study reports (it ran "
        f"{lo:.0e} <= gammadot <= {hi:.0e} at N = {study.N}; here {ours}"
        f"{f', N = {N}' if N else ''}). A number agrees when |ours - study| <= "
        f"2 ours_err + the larger of 5 % of |study| and half a unit of the study's last "
        f"printed digit (0.04 carries 0.005), and differs when it is farther; a value with "
        f"no error that the study's own tolerance does not cover is `inconclusive`. "
        f"Statements that something is larger or smaller, and every trend (a peak, a "
        f"break, a slope), agree when ours is beyond the bound, or the trend stands out, "
        f"by more than 2 errors, differ when it is as clearly on the other side, and are "
        f"`inconclusive` when neither. A row differs when one of its checks differs; "
        f"`not-comparable` means our data cannot test it (the runs are missing, the "
        f"regime it needs is not reached, or a fit behind it does not stand for its "
        f"gammadot -> 0 value), the note says which, and `ours` is then shown in "
        f"parentheses: a number of ours, not of the study's quantity. `input` marks a "
        f"value we configured (phi_J): nothing to compare. Where a row holds several "
        f"checks, each cell labels its values. Verdicts: {summary(rows)}.",
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[c]) for c in COLUMNS) + " |")
    if inputs:
        lines += ["", "Inputs: " + ", ".join(f"`{p}`" for p in inputs) + "."]
    return "\n".join(lines) + "\n"
