"""The study's reported values and statements, as the project carries them.

``analysis/study.yaml`` (shipped with the package) lists every number (S1..)
and trend (A1..) of the study's text with where it was measured, where the
study states it, the regime our data must reach to test it and the test
itself (its format is described at the top of the file). This module loads
and validates it; ``analysis.compare`` applies the tests and the figures
draw the published values through :meth:`Study.value`. Pure Python (PyYAML).

Every problem is a :class:`StudyError` naming the row and the key.
"""
from dataclasses import dataclass
import math
import re
from importlib import resources
from pathlib import Path

#: Test kinds and what their ``study`` entry is.
NUMBER_TESTS = ("equal", "above", "below", "departs")
INTERVAL_TESTS = ("within", "peak", "trough", "kink")
TESTS = NUMBER_TESTS + INTERVAL_TESTS + ("slope",)
#: Tests of values the study reports (not bounds or shapes): their tolerance
#: takes half a unit of the study's last printed digit where that is larger
#: than the relative rule.
ROUNDED_TESTS = ("equal", "within", "departs")
#: The relative part of a number's tolerance unless a check says otherwise.
RELATIVE = 0.05
SOURCES = ("runs", "extrapolated", "phi_J")
RATE_CHOICES = ("all", "lowest", "highest", "lowest_common")
NEED_KEYS = ("max_rate", "lowest_rate_max", "highest_rate_min", "why")
SELECT_KEYS = {"from", "variable", "sign", "alpha", "alpha_min", "alpha_max", "phi",
               "phi_min", "phi_max", "phi_below", "mu", "N", "rate", "field",
               "configured"}
ROW_KEYS = {"id", "kind", "quantity", "where", "measured", "stated", "stated_in", "needs",
            "checks"}
CHECK_KEYS = {"label", "study", "at", "test", "margin", "x", "values", "needs", "printed",
              "unit", "relative"}
#: A number as the study prints it (its digits give its rounding).
PRINTED_NUMBER = re.compile(r"\d+(?:\.(\d+))?")


class StudyError(ValueError):
    """The study file is missing or malformed (one line naming the problem)."""


@dataclass(frozen=True)
class Check:
    """One test of a row: ``values`` says which of our numbers, ``test`` how
    they are compared with ``study``; ``needs`` is the row's merged with the
    check's own."""

    label: str
    study: object
    test: str
    values: dict
    needs: dict
    margin: str = "rule"
    x: str = "alpha"
    at: float = math.nan
    #: the study's number as it prints it ("≈ 0.11"), "" where the study
    #: value is our reading of a statement
    printed: str = ""
    #: the unit of the study's last printed digit (0: exact or not printed)
    unit: float = 0.0
    #: the relative part of the tolerance
    relative: float = RELATIVE

    def unreached(self, rates):
        """Why the shear rates behind one of our numbers do not reach the
        regime this check needs (``lowest_rate_max``, ``highest_rate_min``):
        short facts, [] where they do or where there are no rates."""
        rates = [float(g) for g in rates if math.isfinite(g)]
        needs, out = self.needs, []
        if not rates:
            return out
        if "lowest_rate_max" in needs and min(rates) > needs["lowest_rate_max"] * (1 + 1e-9):
            out.append(f"lowest rate {min(rates):.0e} > {needs['lowest_rate_max']:.0e}")
        if "highest_rate_min" in needs and \
                max(rates) < needs["highest_rate_min"] * (1 - 1e-9):
            out.append(f"highest rate {max(rates):.0e} < {needs['highest_rate_min']:.0e}")
        return out


@dataclass(frozen=True)
class Row:
    id: str
    kind: str
    quantity: str
    where: str
    measured: dict
    stated: str
    stated_in: str
    checks: tuple


@dataclass(frozen=True)
class Study:
    N: int
    rates: tuple
    rows: tuple
    path: str

    @property
    def ids(self):
        return [row.id for row in self.rows]

    def row(self, row_id):
        for row in self.rows:
            if row.id == row_id:
                return row
        raise StudyError(f"study: no row {row_id!r} in {self.path}")

    def value(self, row_id, variable):
        """The study's number for ``variable`` in row ``row_id``, in the sign
        convention of the dataset variable (a row stating ``-gRT0 = 0.045``
        gives ``-0.045`` for ``gRT``)."""
        check = self.check(row_id, variable)
        return float(check.study) * float(check.values.get("sign", 1))

    def check(self, row_id, variable):
        """The check of row ``row_id`` that compares ``variable`` with a
        number of the study (test ``equal``)."""
        for check in self.row(row_id).checks:
            if check.values.get("variable") == variable and check.test == "equal":
                return check
        raise StudyError(f"study: row {row_id} has no number for {variable!r}")


def default_path():
    return resources.files("analysis").joinpath("study.yaml")


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise StudyError(f"study: {where} must be a number, got {value!r}")
    return float(value)


def _check_select(spec, where, top=True):
    if not isinstance(spec, dict):
        raise StudyError(f"study: {where} must be a mapping, got {spec!r}")
    if "ratio" in spec:
        if set(spec) - {"ratio", "pair"}:
            raise StudyError(f"study: {where}: a ratio takes only 'ratio' and 'pair'")
        parts = spec["ratio"]
        if not isinstance(parts, list) or len(parts) != 2:
            raise StudyError(f"study: {where}.ratio must be [numerator, denominator]")
        pair = spec.get("pair", [])
        if not isinstance(pair, list) or set(pair) - {"alpha", "phi", "gammadot"}:
            raise StudyError(f"study: {where}.pair must list keys of alpha, phi, gammadot")
        for k, part in enumerate(parts):
            _check_select(part, f"{where}.ratio[{k}]", top=False)
        return
    if "exponent" in spec:
        if set(spec) != {"exponent"}:
            raise StudyError(f"study: {where}: an exponent takes only 'exponent'")
        _check_select(spec["exponent"], f"{where}.exponent", top=False)
        if spec["exponent"]["from"] != "runs":
            raise StudyError(f"study: {where}.exponent must come from runs")
        return
    unknown = set(spec) - SELECT_KEYS
    if unknown:
        raise StudyError(f"study: {where}: unknown key(s) {', '.join(sorted(unknown))}")
    source = spec.get("from")
    if source not in SOURCES:
        raise StudyError(f"study: {where}.from must be one of {', '.join(SOURCES)}, got "
                         f"{source!r}")
    if source != "phi_J" and not isinstance(spec.get("variable"), str):
        raise StudyError(f"study: {where}.variable must name a dataset variable")
    if source == "extrapolated" and spec.get("phi") in (None, "lowest"):
        raise StudyError(f"study: {where}.phi must be phi_J or a number for a fit")
    if "sign" in spec and spec["sign"] not in (1, -1):
        raise StudyError(f"study: {where}.sign must be 1 or -1")
    alpha = spec.get("alpha", "all")
    if not (alpha in ("all", "ellipsoids") or isinstance(alpha, (int, float, list))):
        raise StudyError(f"study: {where}.alpha must be a number, a list, all or ellipsoids")
    for value in (alpha if isinstance(alpha, list) else []):
        _number(value, f"{where}.alpha")
    phi = spec.get("phi")
    if phi is not None and phi not in ("phi_J", "lowest"):
        _number(phi, f"{where}.phi")
    for key in ("alpha_min", "alpha_max", "phi_min", "phi_max", "phi_below", "mu"):
        if key in spec:
            _number(spec[key], f"{where}.{key}")
    rate = spec.get("rate", "all")
    if isinstance(rate, dict):
        if set(rate) != {"nearest"}:
            raise StudyError(f"study: {where}.rate must be {{nearest: r}} or one of "
                             f"{', '.join(RATE_CHOICES)}")
        _number(rate["nearest"], f"{where}.rate.nearest")
    elif rate not in RATE_CHOICES:
        raise StudyError(f"study: {where}.rate must be {{nearest: r}} or one of "
                         f"{', '.join(RATE_CHOICES)}, got {rate!r}")
    if spec.get("field", "phi_J") not in ("phi_J", "phi_J_used"):
        raise StudyError(f"study: {where}.field must be phi_J or phi_J_used")


def _needs(raw, where):
    if raw is None:
        return {}
    if not isinstance(raw, dict) or set(raw) - set(NEED_KEYS):
        raise StudyError(f"study: {where}.needs takes only {', '.join(NEED_KEYS)}")
    needs = {}
    for key, value in raw.items():
        needs[key] = str(value) if key == "why" else _number(value, f"{where}.needs.{key}")
    if len(needs) > ("why" in needs) and "why" not in needs:
        raise StudyError(f"study: {where}.needs must say why")
    return needs


def _check(raw, row_needs, where):
    if not isinstance(raw, dict):
        raise StudyError(f"study: {where} must be a mapping")
    unknown = set(raw) - CHECK_KEYS
    if unknown:
        raise StudyError(f"study: {where}: unknown key(s) {', '.join(sorted(unknown))}")
    for key in ("label", "study", "test", "values"):
        if key not in raw:
            raise StudyError(f"study: {where} has no {key}")
    test = raw["test"]
    if test not in TESTS:
        raise StudyError(f"study: {where}.test must be one of {', '.join(TESTS)}, got "
                         f"{test!r}")
    study = raw["study"]
    if test in NUMBER_TESTS:
        study = _number(study, f"{where}.study")
    elif test in INTERVAL_TESTS:
        if not (isinstance(study, list) and len(study) == 2):
            raise StudyError(f"study: {where}.study must be [lo, hi] for test {test}")
        study = tuple(_number(v, f"{where}.study") for v in study)
        if study[0] > study[1]:
            raise StudyError(f"study: {where}.study [lo, hi] has lo > hi")
    elif study not in ("negative", "positive"):
        raise StudyError(f"study: {where}.study must be negative or positive for a slope")
    if test in ("peak", "trough", "kink"):
        at = _number(raw.get("at"), f"{where}.at")
    else:
        at = math.nan
    margin = raw.get("margin", "rule")
    if margin not in ("rule", "significant"):
        raise StudyError(f"study: {where}.margin must be rule or significant")
    if margin == "significant" and test not in ("above", "below", "within"):
        raise StudyError(f"study: {where}.margin applies to above, below and within only")
    printed = raw.get("printed", "")
    if not isinstance(printed, str):
        raise StudyError(f"study: {where}.printed must be a string (the study's words)")
    if margin == "significant" and "unit" in raw:
        raise StudyError(f"study: {where}.unit does not apply with margin: significant")
    unit = _unit(raw, test, study, printed, where) if margin == "rule" else 0.0
    relative = _number(raw.get("relative", RELATIVE), f"{where}.relative")
    if not 0 <= relative < 1:
        raise StudyError(f"study: {where}.relative must be in [0, 1)")
    x = raw.get("x", "alpha")
    if x not in ("alpha", "phi", "log_rate"):
        raise StudyError(f"study: {where}.x must be alpha, phi or log_rate")
    _check_select(raw["values"], f"{where}.values")
    needs = {**row_needs, **_needs(raw.get("needs"), where)}
    return Check(label=str(raw["label"]), study=study, test=test, values=raw["values"],
                 needs=needs, margin=margin, x=x, at=at, printed=printed, unit=unit,
                 relative=relative)


def _decimals_unit(token):
    """The unit of the last digit of a printed number: 0.04 -> 0.01, 5 -> 1."""
    decimals = PRINTED_NUMBER.fullmatch(token).group(1)
    return 10.0 ** -len(decimals) if decimals else 1.0


def _unit(raw, test, study, printed, where):
    """The unit of the study's last printed digit for a check: ``unit`` as
    given, else read from ``printed`` (each of the study's numbers must stand
    there), else 0 (our reading of a statement: the relative rule alone)."""
    if "unit" in raw:
        unit = _number(raw["unit"], f"{where}.unit")
        if unit < 0:
            raise StudyError(f"study: {where}.unit must be >= 0")
    elif printed and test in ROUNDED_TESTS:
        tokens = [m.group(0) for m in PRINTED_NUMBER.finditer(printed)]
        units = []
        for number in (study if isinstance(study, tuple) else (study,)):
            hits = [tok for tok in tokens if math.isclose(float(tok), abs(number),
                                                          rel_tol=1e-12, abs_tol=1e-15)]
            if not hits:
                raise StudyError(f"study: {where}.printed {printed!r} does not show the "
                                 f"study's number {number:g}: give unit (that of its last "
                                 "printed digit, 0 if exact)")
            units.append(_decimals_unit(hits[0]))
        return max(units)
    else:
        return 0.0
    if unit and test not in ROUNDED_TESTS:
        raise StudyError(f"study: {where}.unit applies to {', '.join(ROUNDED_TESTS)} only "
                         "(a bound or a shape is not a rounded number)")
    return unit


def load(path=None):
    """The study (validated) from ``path``, default the packaged study.yaml."""
    import yaml

    path = default_path() if path is None else Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, FileNotFoundError) as error:
        raise StudyError(f"study: cannot read {path}: {error.strerror or error}") from None
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise StudyError(f"study: {path} is not valid YAML: "
                         f"{' '.join(str(error).split())}") from None
    if not isinstance(document, dict) or not isinstance(document.get("rows"), list):
        raise StudyError(f"study: {path} has no list 'rows'")
    head = document.get("study") or {}
    try:
        N = int(head["N"])
        rates = tuple(_number(r, "study.rates") for r in head["rates"])
    except (KeyError, TypeError, ValueError):
        raise StudyError(f"study: {path} needs study: {{N: ..., rates: [lo, hi]}}") from None
    rows, seen = [], set()
    for k, raw in enumerate(document["rows"]):
        if not isinstance(raw, dict) or not isinstance(raw.get("id"), str):
            raise StudyError(f"study: row {k} of {path} has no id")
        where = f"row {raw['id']}"
        if raw["id"] in seen:
            raise StudyError(f"study: {where} appears twice")
        seen.add(raw["id"])
        unknown = set(raw) - ROW_KEYS
        if unknown:
            raise StudyError(f"study: {where}: unknown key(s) {', '.join(sorted(unknown))}")
        for key in ("kind", "quantity", "where", "measured", "stated", "stated_in", "checks"):
            if key not in raw:
                raise StudyError(f"study: {where} has no {key}")
        if raw["kind"] not in ("number", "trend"):
            raise StudyError(f"study: {where}.kind must be number or trend")
        if not isinstance(raw["measured"], dict) or \
                set(raw["measured"]) != {"alpha", "phi", "gammadot"}:
            raise StudyError(f"study: {where}.measured must give alpha, phi and gammadot")
        if not isinstance(raw["checks"], list) or not raw["checks"]:
            raise StudyError(f"study: {where}.checks must be a non-empty list")
        needs = _needs(raw.get("needs"), where)
        checks = tuple(_check(c, needs, f"{where} check {j}")
                       for j, c in enumerate(raw["checks"]))
        rows.append(Row(id=raw["id"], kind=raw["kind"], quantity=str(raw["quantity"]),
                        where=str(raw["where"]), measured=dict(raw["measured"]),
                        stated=str(raw["stated"]), stated_in=str(raw["stated_in"]),
                        checks=checks))
    return Study(N=N, rates=rates, rows=tuple(rows), path=str(path))
