"""What runs cost: the engine-speed model, the estimate of a scale before
running it, and the cost–accuracy study (its table and the defaults it
supports).

Pure Python (numpy, pandas, xarray, yaml): it reads run files and the
measured engine speed and runs nothing.

**Speed model.** The engine advances ``speed(alpha, integrator)``
particle-steps per CPU second on one thread (``engine bench``); the table of
measured speeds lives in one file, ``workflow/engine_speed.yaml``, written by
``python -m analysis engine-speed`` from the benchmark's JSON lines. Spheres
(``alpha = 1``, closed-form contacts) have their own entry; for a spheroid the
speed is interpolated linearly in ``alpha`` between the measured aspect ratios
(clamped at the ends). Where the table holds several sizes ``N``, the speed
per particle changes with ``N`` by a size factor (``EngineSpeed.size_factor``:
measured ratio to the reference size, interpolated in ``log N``, one for the
spheres and one for all spheroids); with one size it is independent of ``N``.
It is taken as independent of ``phi``, ``gammadot``, ``dt`` and the solver
tolerance. A run of strain ``warmup + production`` at time step ``dt`` takes

    steps = (warmup_strain + production_strain) / (gammadot dt)
    seconds = steps N / speed(alpha, integrator, N)

(preparation and sampling are not counted: small at the scales of the study).

**Cost–accuracy study.** Runs of one reference scene, each differing from a
tight reference in one setting (a *series*): the time step for each
integrator (``dt-heun``, ``dt-verlet``), the contact-solver tolerance
(``tolerance``) and ``N`` are *systematic* series: their error is the
deviation ``|x - x_ref|`` of an observable from the reference, with the
combined statistical error ``dev_err = sqrt(err^2 + err_ref^2)``; the
systematic error itself is estimated as ``sqrt(max(0, dev^2 - dev_err^2))``
(the noise of both runs taken out of the deviation: ``E[dev^2] = bias^2 +
dev_err^2``). The production strain (``strain``) is the *statistical* series:
its error is the run's own statistical error ``err`` (its deviation from the
reference is in the table as well: with the same seed and settings these
runs are the first part of the reference's trajectory, so it shows how far a
short run's mean is from the long run's, transients included).

Each systematic setting and the reference may run as several independent
replicas (different seeds, ``combine_replicas``): the table holds their mean
and its error; a deviation's error falls as ``1 / sqrt(replicas)``.

The yardstick is the statistical error of the scale's standard run
(``standard_errors``): the error of one run of the longest strain, scaled as
``err sqrt(strain / standard_strain)`` (errors of time averages fall as
``strain^-1/2``), the median over the runs of that strain at the reference's
``N``. The longest runs are used because their blocking analysis reaches the
longest blocks: the errors that short runs report for themselves are too
small when the correlations are long (they are then flagged
``error_reliable = 0`` in the run files).

A setting is judged per observable (``verdict``): ``within`` when ``|dev| +
2 dev_err`` stays at or below the yardstick, ``outside`` when ``|dev| - 2
dev_err`` exceeds it, else ``unresolved``; ``recommend`` takes only settings
within.
"""
import dataclasses
import json
import math
from pathlib import Path

import numpy as np

#: Observables whose accuracy the study measures (docs/model.md, section 5).
OBSERVABLES = ("p", "v_over_w", "W", "frac_T", "frac_X", "frac_R")
#: Diagnostics read from every run (not judged): the power input and the
#: balance ``power_in - power_dissipated``, whose relative residual
#: ``power_residual`` responds to the time step (docs/cost-study.md).
DIAGNOSTICS = ("power_in", "power_balance")
#: Series of the study: what each varies, and the kind of error it shows.
SYSTEMATIC = ("dt-heun", "dt-verlet", "tolerance", "N")
STATISTICAL = ("strain",)
SERIES = SYSTEMATIC + STATISTICAL
#: Safety factor and fixed minutes (start-up) of a run's requested runtime.
RUNTIME_SAFETY = 1.5
RUNTIME_OVERHEAD_MINUTES = 1
#: Size of the benchmark when a speed table does not say (``engine bench``'s default).
REFERENCE_N = 1024


class CostError(ValueError):
    """Bad speed table, plan or cost run (one-line message)."""


# --------------------------------------------------------------------------
# the speed model


@dataclasses.dataclass(frozen=True)
class EngineSpeed:
    """Measured speeds: ``rows`` of ``(alpha, integrator, particle-steps per
    second, N)`` (a row without ``N`` was measured at the ``N`` of
    ``source["context"]``, else ``REFERENCE_N``); ``source`` says how and where
    they were measured."""

    rows: tuple
    source: dict = dataclasses.field(default_factory=dict)
    #: Measured speed-ups of several threads: ``(alpha, integrator, threads,
    #: speed-up)``, the speed at ``threads`` over the speed at one thread,
    #: both measured in one run (``thread_speedups`` of the speed file).
    speedups: tuple = ()

    def __post_init__(self):
        context_N = int((self.source.get("context") or {}).get("N", REFERENCE_N))
        object.__setattr__(self, "rows", tuple(
            (float(r[0]), str(r[1]), float(r[2]), int(r[3]) if len(r) > 3 else context_N)
            for r in self.rows))

    def speed(self, alpha, integrator, N=None):
        """Particle-steps per second of a scene (module docstring): the speed
        interpolated in ``alpha`` at the reference size (the ``N`` measured
        for most aspect ratios), times the size factor at ``N``."""
        by_size = self._measured(float(alpha), integrator)
        reference = self.reference_N(alpha, integrator)
        base = _interpolate_alpha(float(alpha), by_size[reference])
        if N is None or len(by_size) == 1:
            return base
        return base * self.size_factor(alpha, integrator, N)

    def size_factor(self, alpha, integrator, N):
        """Speed at ``N`` over the speed at the reference size, for spheres or
        for spheroids (one factor for every aspect ratio): at each measured
        ``N`` the mean ratio of its measured speeds to the reference size's
        at the same ``alpha``, interpolated linearly in ``log N`` between
        measured sizes and constant beyond them."""
        by_size = self._measured(float(alpha), integrator)
        reference = by_size[self.reference_N(alpha, integrator)]
        sizes = sorted(by_size)
        factors = [float(np.mean([s / _interpolate_alpha(a, reference)
                                  for a, s in by_size[n]])) for n in sizes]
        return float(np.interp(math.log(float(N)), np.log(sizes), factors))

    def reference_N(self, alpha, integrator):
        """The size at which most aspect ratios were measured (the smaller
        one on a tie)."""
        by_size = self._measured(float(alpha), integrator)
        return max(by_size, key=lambda n: (len(by_size[n]), -n))

    def sizes(self):
        """The measured ``N``, sorted."""
        return sorted({n for _, _, _, n in self.rows})

    def _measured(self, alpha, integrator):
        """``{N: [(alpha, speed), ...]}`` of spheres (``alpha = 1``) or of
        spheroids, for ``integrator``."""
        sphere = alpha == 1.0
        by_size = {}
        for a, i, s, n in self.rows:
            if i == integrator and (a == 1.0) == sphere and (sphere or a > 1.0):
                by_size.setdefault(n, []).append((a, s))
        if not by_size:
            kind = "spheres" if sphere else "spheroids"
            raise CostError(f"engine speed: no measured speed for {kind} with the "
                            f"{integrator} integrator")
        return {n: sorted(points) for n, points in by_size.items()}

    def speedup(self, alpha, integrator, threads):
        """How much faster ``threads`` threads run than one: 1 for one
        thread; else the measured speed-ups at that thread count, of spheres
        or of spheroids (interpolated in ``alpha``, constant beyond the
        measured ones); None where none was measured."""
        if int(threads) == 1:
            return 1.0
        sphere = float(alpha) == 1.0
        points = sorted((a, s) for a, i, n, s in self.speedups
                        if i == integrator and n == int(threads) and (a == 1.0) == sphere)
        if not points:
            return None
        return _interpolate_alpha(float(alpha), points)

    def run_seconds(self, alpha, N, gammadot, dt, integrator, warmup_strain, strain,
                    threads=1):
        """Expected wall seconds of one run on ``threads`` threads (module
        docstring; its CPU time is ``threads`` times this)."""
        speedup = self.speedup(alpha, integrator, threads)
        if speedup is None:
            raise CostError(f"engine speed: no measured speed-up of {threads} threads for "
                            f"alpha {float(alpha):g} with the {integrator} integrator")
        return run_steps(gammadot, dt, warmup_strain, strain) * int(N) \
            / self.speed(alpha, integrator, N) / speedup


def _interpolate_alpha(alpha, points):
    """Linear interpolation of ``[(alpha, speed), ...]`` in ``alpha``,
    constant beyond the measured ones."""
    return float(np.interp(alpha, [a for a, _ in points], [s for _, s in points]))


def run_steps(gammadot, dt, warmup_strain, strain):
    """Time steps of a run of ``warmup_strain + strain`` at ``gammadot``, ``dt``."""
    return (float(warmup_strain) + float(strain)) / (float(gammadot) * float(dt))


def expected_minutes(seconds):
    """The runtime to ask a cluster for: the expected time with a safety
    factor, plus start-up, in whole minutes."""
    return max(1, math.ceil(RUNTIME_SAFETY * seconds / 60 + RUNTIME_OVERHEAD_MINUTES))


def load_speed(path):
    """Read the speed table (``workflow/engine_speed.yaml``)."""
    import yaml

    try:
        with open(path) as handle:
            document = yaml.safe_load(handle)
    except (OSError, yaml.YAMLError) as error:
        raise CostError(f"engine speed: cannot read {path}: {error}") from None
    try:
        source = {k: v for k, v in document.items() if k != "speeds"}
        context_N = int((source.get("context") or {}).get("N", REFERENCE_N))
        rows = tuple((float(r["alpha"]), str(r["integrator"]),
                      float(r["particle_steps_per_second"]), int(r.get("N", context_N)))
                     for r in document["speeds"])
    except (KeyError, TypeError, ValueError, AttributeError) as error:
        raise CostError(f"engine speed: {path} needs a list 'speeds' of alpha, "
                        f"integrator, particle_steps_per_second and N ({error})") from None
    if any(s <= 0 or not math.isfinite(s) for _, _, s, _ in rows):
        raise CostError(f"engine speed: {path} has a speed that is not > 0")
    if any(n < 1 for _, _, _, n in rows):
        raise CostError(f"engine speed: {path} has an N that is not >= 1")
    try:
        speedups = tuple((float(r["alpha"]), str(r["integrator"]), int(r["threads"]),
                          float(r["speedup"]))
                         for r in document.get("thread_speedups") or ())
    except (KeyError, TypeError, ValueError) as error:
        raise CostError(f"engine speed: {path}: thread_speedups needs alpha, integrator, "
                        f"threads and speedup ({error})") from None
    if any(n < 2 or not (s > 0 and math.isfinite(s)) for _, _, n, s in speedups):
        raise CostError(f"engine speed: {path} has a thread speed-up that is not of >= 2 "
                        "threads and > 0")
    return EngineSpeed(rows, {k: v for k, v in source.items() if k != "thread_speedups"},
                       speedups)


def thread_speedups(bench_lines):
    """``[{alpha, integrator, N, threads, speedup}]`` from ``engine bench``
    JSON lines of one run at one and at several threads: per (alpha,
    integrator, N) the mean speed at each thread count over the mean at one."""
    rows = []
    for (alpha, integrator, N), by_threads in _by_threads(bench_lines):
        if 1 not in by_threads:
            continue
        one = float(np.mean(by_threads[1]))
        rows.extend({"alpha": alpha, "integrator": integrator, "N": N, "threads": n,
                     "speedup": float(f"{np.mean(v) / one:.3g}")}
                    for n, v in sorted(by_threads.items()) if n > 1)
    if not rows:
        raise CostError("engine speed: no (alpha, integrator) measured at one thread and "
                        "at several in the bench lines")
    return rows


#: Single rounds of the thread command whose speed-ups differ by more than
#: this factor are reported as a machine that changed speed during the runs
#: (a shared host: docs/performance.md, "Current speed").
THREAD_ROUND_SPREAD = 1.4


def thread_speedup_rounds(bench_lines):
    """``{(alpha, integrator, N, threads): [speed-up of each round]}`` from
    the same lines as ``thread_speedups``: the ``r``-th measurement at
    ``threads`` over the ``r``-th at one thread (the rounds of the thread
    command alternate one and several threads), as many rounds as both
    have. Their spread says whether the machine kept its speed through the
    runs."""
    return {(*key, n): [several / one for one, several in zip(by_threads[1], speeds)]
            for key, by_threads in _by_threads(bench_lines) if 1 in by_threads
            for n, speeds in sorted(by_threads.items()) if n > 1}


#: A thread of a team that waited more than this share of its time at the
#: barriers (``team_wait_share`` of ``engine bench``) waited for one that ran
#: slower than it, or its block had less work: reported per round.
TEAM_WAIT_REPORTED = 0.1


def thread_round_waits(bench_lines):
    """``{(alpha, integrator, N, threads): [largest team wait share of each
    round, or None]}`` from the same lines as ``thread_speedups``: the
    share of its time that the most idle thread of a round's team spent
    waiting at barriers (``team_wait_share``; ``None`` where the line has
    none). A team whose threads run at one speed on balanced blocks waits a
    few per cent."""
    def largest_wait(record):
        shares = record.get("team_wait_share")
        return max(shares) if shares else None
    return {(*key, n): waits
            for key, by_threads in _by_threads(bench_lines, largest_wait)
            for n, waits in sorted(by_threads.items()) if n > 1}


def _by_threads(bench_lines, value=None):
    """``[((alpha, integrator, N), {threads: [values in order]})]``, sorted,
    of ``engine bench`` JSON lines: the speeds, or with ``value`` (a
    function of a line) its values."""
    measured = {}
    for record in _bench_records(bench_lines):
        key = (float(record["alpha"]), str(record["integrator"]),
               int(record.get("N", REFERENCE_N)))
        measured.setdefault(key, {}).setdefault(int(record.get("threads", 1)), []).append(
            float(record["particle_steps_per_second"]) if value is None else value(record))
    return sorted(measured.items())


def _bench_records(lines):
    """The JSON records of ``engine bench`` output (other lines skipped)."""
    for line in lines:
        line = line.strip()
        if line.startswith("{"):
            yield json.loads(line)


def _bench_speeds(lines):
    """``({(alpha, integrator, N): [speeds]}, context)`` of ``engine bench``
    JSON lines (other lines skipped)."""
    measured = {}
    context = {}
    for record in _bench_records(lines):
        if int(record.get("threads", 1)) != 1:
            continue  # the table is of one thread
        key = (float(record["alpha"]), str(record["integrator"]),
               int(record.get("N", REFERENCE_N)))
        measured.setdefault(key, []).append(float(record["particle_steps_per_second"]))
        context = {k: record[k] for k in ("phi", "gammadot", "dt", "threads",
                                          "numba_version", "warmup_strain") if k in record}
    return measured, context


def speed_document(bench_lines, command, machine, size_lines=None, size_command=None):
    """The speed table (a dict for YAML) from ``engine bench`` JSON lines
    (one thread; repeated (alpha, integrator) measurements are averaged).

    ``size_lines``: bench lines at several ``N`` under one common condition
    (a short warm-up: a steady-state warm-up of ``N = 65536`` would take an
    hour per aspect ratio). A size ``N`` other than the main lines' then gets
    the row ``speed(N) = speed_main(N_ref) x speed_size(N) / speed_size(N_ref)``
    per (alpha, integrator) measured at both: the ratio between sizes under
    the common condition, applied to the steady-state speed. Each such row
    keeps its measured speed and ratio (``size_bench_speed``, ``size_ratio``)."""
    measured, context = _bench_speeds(bench_lines)
    if not measured:
        raise CostError("engine speed: no benchmark lines (JSON) in the input")
    speeds = [{"alpha": a, "integrator": i, "N": n,
               "particle_steps_per_second": float(f"{np.mean(v):.4g}")}
              for (a, i, n), v in sorted(measured.items())]
    document = {"command": command, "machine": machine, "context": context}
    if size_lines is not None:
        sized, size_context = _bench_speeds(size_lines)
        main_N = {n for _, _, n in measured}
        if len(main_N) != 1:
            raise CostError("engine speed: with size lines, the main lines must be of one N")
        reference = main_N.pop()
        added = 0
        for (a, i, n), values in sorted(sized.items()):
            if n == reference or (a, i, reference) not in sized \
                    or (a, i, reference) not in measured:
                continue
            ratio = float(np.mean(values)) / float(np.mean(sized[(a, i, reference)]))
            speeds.append({"alpha": a, "integrator": i, "N": n,
                           "particle_steps_per_second": float(
                               f"{np.mean(measured[(a, i, reference)]) * ratio:.4g}"),
                           "size_bench_speed": float(f"{np.mean(values):.4g}"),
                           "size_ratio": float(f"{ratio:.4g}")})
            added += 1
        if not added:
            raise CostError("engine speed: the size lines share no (alpha, integrator) "
                            f"with the main lines at N = {reference}")
        document["size_command"] = size_command
        document["size_context"] = size_context
    document["speeds"] = speeds
    return document


# --------------------------------------------------------------------------
# the estimate of a scale


def estimate(plan, speed):
    """CPU hours per target and in all.

    ``plan`` maps a target name to its runs, each a dict with ``path,
    alpha, N, gammadot, dt, integrator, warmup_strain, strain``; a run in
    several targets counts once in the total. Returns a ``pandas.DataFrame``
    with one row per target (``runs``, ``particle_steps``, ``cpu_hours``,
    ``longest_run_hours``) and a last row ``total``."""
    import pandas as pd

    rows, everything = [], {}
    for target, runs in plan.items():
        unique = {run["path"]: run for run in runs}
        everything.update(unique)
        rows.append(_estimate_row(target, unique.values(), speed))
    rows.append(_estimate_row("total", everything.values(), speed))
    return pd.DataFrame(rows)


def _estimate_row(target, runs, speed):
    steps = seconds = longest = 0.0
    count = 0
    for run in runs:
        run_steps_ = run_steps(run["gammadot"], run["dt"], run["warmup_strain"],
                               run["strain"]) * int(run["N"])
        threads = int(run.get("threads", 1))
        cost = threads * speed.run_seconds(run["alpha"], run["N"], run["gammadot"], run["dt"],
                                           run["integrator"], run["warmup_strain"],
                                           run["strain"], threads)
        steps += run_steps_
        seconds += cost
        longest = max(longest, cost)
        count += 1
    return {"target": target, "runs": count, "particle_steps": steps,
            "cpu_hours": seconds / 3600, "longest_run_hours": longest / 3600}


def format_estimate(table, scale, speed, assumptions=(), critical_days=None):
    """The estimate as text (what ``snakemake estimate`` prints).
    ``critical_days``: target -> the critical path of its runs in days
    (plan.schedule), a column where given."""
    critical_days = critical_days or {}
    lines = [f"Expected CPU time of scale '{scale}' (a run's threads times its wall time; "
             f"from measured engine speeds, nothing run):", ""]
    width = max(len(str(t)) for t in table["target"])
    lines.append(f"{'target':<{width}}  {'runs':>6}  {'particle-steps':>14}  "
                 f"{'CPU hours':>10}  {'longest run (h)':>15}  {'critical path (d)':>17}")
    for row in table.itertuples():
        if row.target == "total":
            lines.append("-" * (width + 74))
        days = critical_days.get(row.target)
        days = "" if days is None else f"{days:.3g}"
        lines.append(f"{row.target:<{width}}  {row.runs:>6d}  {row.particle_steps:>14.3e}  "
                     f"{row.cpu_hours:>10.4g}  {row.longest_run_hours:>15.3g}  {days:>17}")
    lines.append("")
    lines.append("Runs shared by several targets count once in the total. The critical "
                 "path: the longest chain of runs that wait for one another (each starts "
                 "from the next higher rate's steady state, a ladder at a phi_J still to be "
                 "determined waits for its scan), one thread a run.")
    lines.append("Speeds (particle-steps per second): " + ", ".join(
        f"alpha {a:g} {i} N {n} {s:.3g}" for a, i, s, n in speed.rows)
        + (f" (measured: {speed.source.get('machine', '?')})" if speed.source else ""))
    if len(speed.sizes()) == 1:
        lines.append(f"Assumption: speed per particle independent of N (measured at N = "
                     f"{speed.sizes()[0]} only)")
    else:
        lines.append("Assumption: speed per particle interpolated in log N between the "
                     f"measured N = {', '.join(str(n) for n in speed.sizes())} (one size "
                     "factor for spheres, one for every spheroid), constant beyond them")
    lines.extend(f"Assumption: {text}" for text in assumptions)
    return "\n".join(lines)


def format_breakdown(runs, speed, key):
    """The grid's runs grouped by ``key`` (a run field, e.g. ``"N"``): runs,
    CPU hours, the mean planned warm-up and production strain, and how many
    have their strains decided by accuracy (``run["accuracy"]``), as text."""
    groups = {}
    for run in runs:
        groups.setdefault(run[key], []).append(run)
    lines = [f"Grid runs by {key} (planned strains):", "",
             f"{key:>8}  {'runs':>6}  {'CPU hours':>10}  {'warm-up':>7}  {'production':>10}  "
             f"{'by accuracy':>11}"]
    for value in sorted(groups):
        group = groups[value]
        hours = sum(int(r.get("threads", 1)) * speed.run_seconds(
            r["alpha"], r["N"], r["gammadot"], r["dt"], r["integrator"], r["warmup_strain"],
            r["strain"], int(r.get("threads", 1))) for r in group) / 3600
        warmup = float(np.mean([r["warmup_strain"] for r in group]))
        strain = float(np.mean([r["strain"] for r in group]))
        decided = sum(bool(r.get("accuracy")) for r in group)
        lines.append(f"{value:>8}  {len(group):>6d}  {hours:>10.4g}  {warmup:>7.3g}  "
                     f"{strain:>10.3g}  {decided:>11d}")
    return "\n".join(lines)


# --------------------------------------------------------------------------
# the cost-accuracy study


def read_cost_run(path):
    """One run of the study: its settings, CPU times and observables (with
    the Gamma-method errors recomputed from its series, docs/errors.md), or
    ``status = "unstable"`` for a run the engine stopped with a numerical
    instability (written by ``record_unstable``)."""
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise CostError(f"cost: run file {path} is missing")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds = ds.load()
    except Exception as error:  # netCDF4 raises several kinds
        raise CostError(f"cost: cannot read {path}: {error}") from None
    attrs = ds.attrs
    if attrs.get("status") == "unstable":
        return {"status": "unstable", "message": str(attrs.get("message", ""))}
    record = {"status": "ok", "message": ""}
    # the errors recomputed from the run's series (analysis/errors.py)
    from .aggregate import reestimated

    ds = reestimated(ds)
    for key in ("dt", "integrator", "contact_tolerance", "production_strain",
                "warmup_strain", "N", "gammadot", "steps", "cpu_time",
                "stepping_cpu_time", "wall_time"):
        record[key] = attrs.get(key, math.nan)
    if not np.isfinite(float(record["stepping_cpu_time"])):
        raise CostError(f"cost: {path} records no stepping_cpu_time (run it again "
                        f"with this engine)")
    strain_total = float(record["steps"]) * float(record["gammadot"]) * float(record["dt"])
    record["cpu_per_strain"] = float(record["stepping_cpu_time"]) / strain_total
    record["production_cpu_time"] = record["cpu_per_strain"] \
        * float(record["production_strain"])
    for name in OBSERVABLES + DIAGNOSTICS:
        record[name] = float(ds[name].values) if name in ds else math.nan
        record[f"{name}_err"] = float(ds[f"{name}_err"].values) \
            if f"{name}_err" in ds else math.nan
    return record


def record_unstable(log_path, out, settings=None, command=None):
    """Write the marker of a run that stopped with a numerical instability:
    a netCDF file with ``status = "unstable"`` and the engine's message (the
    last ``error:`` line of its log)."""
    import xarray as xr

    from .aggregate import write

    lines = Path(log_path).read_text().splitlines() if Path(log_path).is_file() else []
    errors = [line for line in lines if line.startswith("error:")]
    message = errors[-1] if errors else (lines[-1] if lines else "")
    if "instability" not in message:
        raise CostError(f"cost: {log_path} does not report a numerical instability "
                        f"({message or 'empty log'})")
    ds = xr.Dataset(attrs={"status": "unstable", "message": message,
                           "title": "shearjam cost study: run stopped unstable",
                           **{k: v for k, v in (settings or {}).items()}})
    write(ds, out, command)
    return message


def cost_table(plan, reference, standard_strain, current=None):
    """The study's table (a ``pandas.DataFrame``).

    ``plan``: entries ``{"series", "value", "paths", "settings"}``
    (``paths``: the setting's independent replicas, one run file each, or
    ``path`` for one; settings: ``dt, integrator, contact_tolerance, strain,
    N``, used for unstable runs); ``reference``: the reference run's path or
    the paths of its replicas; ``standard_strain``: the production strain of
    the scale's standard runs; ``current``: the scale's defaults ``{dt,
    integrator, contact_tolerance}`` (or None).

    One row per entry plus a ``reference`` row and a ``standard`` row (kind
    ``threshold``: ``<name>_error`` is the statistical error of a standard
    run, ``standard_errors``). A row's replicas are combined
    (``combine_replicas``): the value is their mean, ``_err`` its error from
    the runs' own errors, ``_run_err`` the error of one run (their rms),
    ``_spread_err`` the error of the mean from the replicas' spread (a check
    on ``_err``; NaN for one replica), ``replicas`` how many. Per observable:
    the deviation ``_dev = x - x_ref`` with ``_dev_err = sqrt(err^2 +
    err_ref^2)`` (0 and 0 for the reference's own runs), ``_error`` (``|dev|``
    in systematic series, ``err`` in the statistical one), ``_ratio`` =
    ``_error`` over the standard run's statistical error ``sigma`` (and
    ``_dev_err_ratio`` = ``dev_err / sigma``), for the
    systematic series ``_sys = sqrt(max(0, dev^2 - dev_err^2))`` (the
    estimated systematic error) and ``_sys_ratio``, and ``_verdict``
    (``verdict``): ``within`` when ``|dev| + 2 dev_err <= sigma``,
    ``outside`` when ``|dev| - 2 dev_err > sigma``, else ``unresolved``. A
    setting's ``verdict`` is ``unstable`` for an unstable run, else
    ``outside`` if any observable is, else ``unresolved`` if any is, else
    ``within`` (the reference: ``within``; the strain series and the
    threshold: empty). ``within`` is ``verdict == "within"`` (confidently
    within: what ``recommend`` takes). The combined error assumes independent
    runs; a setting's replica ``k`` starts from the same initial state as the
    reference's replica ``k`` (same seed), so their deviations stay
    correlated for a while and ``dev_err`` is an upper bound on the noise.
    ``default`` marks the rows that hold the current defaults
    (``default_rows``; none without ``current``)."""
    import pandas as pd

    reference_paths = _paths(reference)
    ref = combine_replicas([read_cost_run(path) for path in reference_paths])
    if ref["status"] != "ok":
        raise CostError(f"cost: the reference run {', '.join(reference_paths)} is not "
                        f"usable ({ref['message']})")
    same_as_reference = {Path(path).resolve() for path in reference_paths}
    rows = [_row("reference", "reference", "", reference_paths, ref, ref, same=True)]
    for entry in plan:
        series = entry["series"]
        if series not in SERIES:
            raise CostError(f"cost: unknown series {series!r} (one of {', '.join(SERIES)})")
        paths = _paths(entry.get("paths", entry.get("path")))
        record = combine_replicas([read_cost_run(path) for path in paths])
        for key, value in (entry.get("settings") or {}).items():
            name = "production_strain" if key == "strain" else key
            if record["status"] != "ok" or name not in record:
                record[name] = value
        kind = "systematic" if series in SYSTEMATIC else "statistical"
        same = {Path(path).resolve() for path in paths} == same_as_reference
        rows.append(_row(series, kind, entry["value"], paths, record, ref, same))
    table = pd.DataFrame(rows)
    threshold = standard_errors(table, standard_strain)
    standard = {"series": "standard", "kind": "threshold", "value": str(standard_strain),
                "status": "estimate", "production_strain": float(standard_strain)}
    for name in OBSERVABLES:
        standard[f"{name}_error"] = threshold[name]
    table = pd.concat([table, pd.DataFrame([standard])], ignore_index=True)
    systematic = (table["kind"] == "systematic").values
    verdicts = []
    for name in OBSERVABLES:
        table[f"{name}_ratio"] = table[f"{name}_error"] / threshold[name]
        table[f"{name}_dev_err_ratio"] = table[f"{name}_dev_err"] / threshold[name]
        dev = table[f"{name}_dev"].astype(float).values
        dev_err = table[f"{name}_dev_err"].astype(float).values
        sys_error = np.sqrt(np.maximum(0.0, dev ** 2 - dev_err ** 2))
        table[f"{name}_sys"] = np.where(systematic, sys_error, np.nan)
        table[f"{name}_sys_ratio"] = table[f"{name}_sys"] / threshold[name]
        judged = [verdict(d, e, threshold[name]) if s and status == "ok" else None
                  for d, e, s, status in zip(dev, dev_err, systematic, table["status"])]
        table[f"{name}_verdict"] = judged
        if np.isfinite(threshold[name]):
            verdicts.append(judged)
    table["verdict"] = [
        _setting_verdict(kind, status, [v[k] for v in verdicts])
        for k, (kind, status) in enumerate(zip(table["kind"], table["status"]))]
    table["within"] = [v == "within" if v is not None else None for v in table["verdict"]]
    table["default"] = default_rows(table, current)
    return table


#: How many errors of the deviation a verdict must stand clear of the threshold.
VERDICT_ERRORS = 2.0


def verdict(dev, dev_err, threshold):
    """``within`` when the deviation, ``VERDICT_ERRORS`` of its errors
    included, stays at or below ``threshold`` (``|dev| + 2 dev_err <=
    threshold``); ``outside`` when it exceeds it even less them (``|dev| - 2
    dev_err > threshold``); ``unresolved`` between (the interval straddles
    the threshold: longer runs or more replicas would decide)."""
    dev, dev_err = abs(float(dev)), float(dev_err)
    if not (math.isfinite(dev) and math.isfinite(dev_err)):
        return "unresolved"
    if dev + VERDICT_ERRORS * dev_err <= threshold:
        return "within"
    if dev - VERDICT_ERRORS * dev_err > threshold:
        return "outside"
    return "unresolved"


def _setting_verdict(kind, status, observables):
    """A row's verdict from its observables' (module docstring of
    ``cost_table``)."""
    if kind == "reference":
        return "within"
    if kind != "systematic":
        return None
    if status != "ok":
        return "unstable"
    for outcome in ("outside", "unresolved"):
        if outcome in observables:
            return outcome
    return "within"


def _paths(paths):
    """A path or a list of paths, as a list of strings (at least one)."""
    if isinstance(paths, (str, Path)):
        paths = [paths]
    paths = [str(path) for path in (paths or [])]
    if not paths:
        raise CostError("cost: a plan entry has no run file (paths)")
    return paths


def combine_replicas(records):
    """One record from the independent replicas of a setting
    (``read_cost_run`` records): unstable if any is (its message); else per
    observable the mean, its error ``sqrt(sum err_k^2) / K`` (the runs' own
    errors, the runs independent), the error of one run ``_run_err`` (their
    rms), the error of the mean from the spread of the replicas
    ``_spread_err = std(x_k) / sqrt(K)`` (NaN for K = 1), and the settings
    and CPU times of the first run with the CPU times averaged (the cost of
    one run)."""
    K = len(records)
    unstable = [r for r in records if r["status"] != "ok"]
    if unstable:
        return dict(unstable[0], replicas=K, unstable_replicas=len(unstable))
    combined = dict(records[0], replicas=K)
    for key in ("steps", "cpu_time", "stepping_cpu_time", "wall_time", "cpu_per_strain",
                "production_cpu_time"):
        combined[key] = float(np.mean([float(r[key]) for r in records]))
    for name in OBSERVABLES + DIAGNOSTICS:
        x = np.array([float(r[name]) for r in records])
        err = np.array([float(r[f"{name}_err"]) for r in records])
        combined[name] = float(np.mean(x))
        combined[f"{name}_err"] = float(math.sqrt(np.sum(err ** 2)) / K)
        combined[f"{name}_run_err"] = float(math.sqrt(np.mean(err ** 2)))
        combined[f"{name}_spread_err"] = float(np.std(x, ddof=1) / math.sqrt(K)) \
            if K > 1 else math.nan
    return combined


def default_rows(table, current):
    """Which rows hold the current defaults ``{dt, integrator,
    contact_tolerance}``: in the time-step series of the current integrator
    the row at the current ``dt``, in the tolerance series the row at the
    current tolerance. Each run differs from the reference in one setting, so
    a row is judged by the setting its series varies (as ``recommend`` judges
    the defaults); the reference row, ``N`` and the strain series never are.
    A boolean array (all false for ``current`` None)."""
    flags = np.zeros(len(table), dtype=bool)
    if current is None:
        return flags
    try:
        dt, integrator = float(current["dt"]), str(current["integrator"])
        tolerance = float(current["contact_tolerance"])
    except (KeyError, TypeError, ValueError) as error:
        raise CostError(f"cost: the current defaults need dt, integrator and "
                        f"contact_tolerance ({error!r})") from None
    series = table["series"].values
    flags |= (series == f"dt-{integrator}") & _same(table["dt"].astype(float), dt)
    flags |= (series == "tolerance") & _same(
        table["contact_tolerance"].astype(float), tolerance)
    return flags


def _row(series, kind, value, paths, record, ref, same):
    row = {"series": series, "kind": kind, "value": str(value), "status": record["status"],
           "message": record.get("message", ""), "path": " ".join(paths),
           "replicas": record.get("replicas", len(paths))}
    for key in ("dt", "integrator", "contact_tolerance", "production_strain", "N",
                "steps", "cpu_time", "stepping_cpu_time", "cpu_per_strain",
                "production_cpu_time"):
        row[key] = record.get(key, math.nan)
    for name in OBSERVABLES:
        x, err = record.get(name, math.nan), record.get(f"{name}_err", math.nan)
        if same:
            dev, dev_err = 0.0, 0.0
        else:
            dev = x - ref[name]
            dev_err = math.hypot(err, ref[f"{name}_err"])
        row[name], row[f"{name}_err"] = x, err
        row[f"{name}_run_err"] = record.get(f"{name}_run_err", err)
        row[f"{name}_spread_err"] = record.get(f"{name}_spread_err", math.nan)
        row[f"{name}_dev"], row[f"{name}_dev_err"] = dev, dev_err
        row[f"{name}_error"] = err if kind in ("statistical", "reference") else abs(dev)
    power_in = record.get("power_in", math.nan)
    row["power_residual"] = record.get("power_balance", math.nan) / power_in \
        if power_in else math.nan
    row["power_residual_err"] = record.get("power_balance_err", math.nan) / power_in \
        if power_in else math.nan
    return row


def standard_errors(table, standard_strain):
    """Statistical error of each observable in a standard run (production
    strain ``standard_strain``): the error of one run (``_run_err``: with
    replicas their rms) of the longest strain, scaled by ``sqrt(strain /
    standard_strain)``; where several settings ran that long at the
    reference's ``N`` (the reference and the time-step and tolerance series:
    the same scene, so the same statistics to first order) the median of
    their errors, so that the yardstick does not rest on the few reference
    runs alone (the median keeps a setting far off, with other fluctuations,
    from moving it)."""
    picked = table[(table["kind"].isin(["statistical", "reference", "systematic"]))
                   & (table["status"] == "ok")]
    reference = table[table["kind"] == "reference"]
    if len(reference):
        picked = picked[picked["N"].astype(float) == float(reference["N"].iloc[0])]
    picked = picked.drop_duplicates("path")
    out = {}
    for name in OBSERVABLES:
        finite = picked[np.isfinite(picked[f"{name}_run_err"].astype(float))]
        if not len(finite):
            out[name] = math.nan
            continue
        strain = finite["production_strain"].astype(float)
        longest = finite[np.isclose(strain, strain.max(), rtol=1e-9, atol=0.0)]
        out[name] = float(np.median(longest[f"{name}_run_err"].astype(float))) * math.sqrt(
            float(strain.max()) / float(standard_strain))
    return out


def recommend(table, current=None):
    """The cheapest settings whose systematic error stays confidently below
    the statistical error of a standard run (every observable ``within``:
    ``verdict``; an ``unresolved`` setting is not taken).

    For each integrator the largest ``dt`` of its series such that it and
    every smaller ``dt`` are stable and within (the reference passes by
    definition); of these the one with the least CPU time per strain. For the
    tolerance the loosest value such that it and every tighter one are within.
    ``current``: the scale's defaults ``{dt, integrator, contact_tolerance}``,
    judged as well where the series holds them (``current_dt_verdict``,
    ``current_tolerance_verdict``: the rows' verdicts, None where the series
    does not hold them). Returns a dict."""
    ref = table[table["series"] == "reference"].iloc[0]
    ref_dt, ref_tol = float(ref["dt"]), float(ref["contact_tolerance"])
    result = {"dt": {}, "notes": []}
    candidates = []
    for integrator in ("heun", "verlet"):
        rows = table[table["series"] == f"dt-{integrator}"].copy()
        if integrator == ref["integrator"]:
            rows = rows[~_same(rows["dt"].astype(float), ref_dt)]
            rows = _concat(rows, table[table["series"] == "reference"])
        rows = rows.assign(_x=rows["dt"].astype(float)).sort_values("_x")
        best = _last_consecutive(rows)
        if best is not None:
            candidates.append((float(best["cpu_per_strain"]), integrator,
                               float(best["dt"])))
            result["dt"][integrator] = float(best["dt"])
        unstable = rows[rows["status"] == "unstable"]["_x"]
        if len(unstable):
            result["notes"].append(f"{integrator}: unstable from dt = {unstable.min():g}")
    if candidates:
        cpu, integrator, dt = min(candidates)
        result.update(integrator=integrator, dt_choice=dt, cpu_per_strain=cpu)
    rows = table[table["series"] == "tolerance"]
    rows = _concat(rows[~_same(rows["contact_tolerance"].astype(float), ref_tol)],
                   table[table["series"] == "reference"])
    rows = rows.assign(_x=rows["contact_tolerance"].astype(float)).sort_values("_x")
    best = _last_consecutive(rows)
    result["contact_tolerance"] = float(best["contact_tolerance"]) if best is not None \
        else ref_tol
    if current is not None:
        result["current"] = dict(current)
        match = table[(table["series"] == f"dt-{current['integrator']}")
                      & _same(table["dt"].astype(float), float(current["dt"]))]
        result["current_dt_verdict"] = _row_verdict(match)
        match = table[(table["series"] == "tolerance") & _same(
            table["contact_tolerance"].astype(float), float(current["contact_tolerance"]))]
        result["current_tolerance_verdict"] = _row_verdict(match)
    return result


def _row_verdict(rows):
    """The verdict of the first of ``rows`` (None for none; ``within`` /
    not for a table without verdicts)."""
    if not len(rows):
        return None
    row = rows.iloc[0]
    if "verdict" in row and isinstance(row["verdict"], str):
        return row["verdict"]
    return "within" if bool(row["within"]) else "outside"


def _same(values, value):
    """Equal to 1e-9 relative (no absolute tolerance: tolerances are tiny)."""
    return np.isclose(values, value, rtol=1e-9, atol=0.0)


def _concat(a, b):
    import pandas as pd

    return pd.concat([a, b]) if len(a) else b


def _last_consecutive(rows):
    """The last row (in the given order) of the leading run of rows that
    are stable and within."""
    best = None
    for _, row in rows.iterrows():
        if row["status"] != "ok" or not bool(row["within"]):
            break
        best = row
    return best


def summary_markdown(table, recommendation):
    """A compact table (series, value, replicas, CPU per strain, per
    observable the deviation and twice its error over the standard
    statistical error, the verdict) and the recommendation."""
    head = ["series", "kind", "value", "runs", "CPU s / strain"] + [
        f"{name}" for name in OBSERVABLES] + ["verdict", "P_bal / P_in"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, row in table.iterrows():
        cells = [row["series"], row["kind"], str(row["value"])]
        if row["kind"] == "threshold":
            cells += ["", ""]
            cells += [f"σ = {row[f'{n}_error']:.2g}" for n in OBSERVABLES]
            cells += ["", ""]
        elif row["status"] != "ok":
            cells += [f"{_count(row)}", row["status"]] + [""] * len(OBSERVABLES) \
                + [str(row.get("verdict") or "unstable"), ""]
        else:
            cells += [f"{_count(row)}", f"{row['cpu_per_strain']:.3g}"]
            if row["kind"] == "systematic":
                cells += [_observable_cell(row, n) for n in OBSERVABLES]
                cells += [str(row["verdict"])]
            else:
                cells += [f"{row[f'{n}_ratio']:.2f}" for n in OBSERVABLES]
                cells += ["within" if row["kind"] == "reference" else ""]
            cells.append(_power_cell(row))
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(
        "Observable columns, in units of the statistical error σ of a standard run: "
        "for systematic series |x - x_ref| / σ ± 2 dev_err / σ (x and x_ref the means "
        f"of the replicas), marked {VERDICT_MARK['outside']} where outside "
        f"(|dev| - 2 dev_err > σ) and {VERDICT_MARK['unresolved']} where unresolved "
        "(the interval straddles σ), unmarked where within (|dev| + 2 dev_err <= σ); "
        "a setting is within when every observable is, outside when one is. For the "
        "strain series and the reference: the (replica mean's) own statistical "
        "error / σ. P_bal / P_in: the power balance's relative residual ± its error "
        "(a diagnostic of the time step, not judged).")
    spread = _spread_check(table)
    if spread:
        lines.append("Replica spread: the error of the mean from the replicas' spread "
                     "over the one from their own errors (median over settings): "
                     + ", ".join(f"{n} {v:.2f}" for n, v in spread.items()) + ".")
    r = recommendation
    if "integrator" in r:
        lines.append(f"Cheapest within: integrator {r['integrator']}, dt = "
                     f"{r['dt_choice']:g} ({r['cpu_per_strain']:.3g} CPU s per strain); "
                     + ", ".join(f"largest dt within for {k}: {v:g}"
                                 for k, v in r["dt"].items())
                     + f"; contact tolerance {r['contact_tolerance']:g}.")
    if "current" in r:
        c = r["current"]
        lines.append(f"Current defaults: {c['integrator']}, dt = {c['dt']:g} "
                     f"({r['current_dt_verdict']}), tolerance "
                     f"{c['contact_tolerance']:g} ({r['current_tolerance_verdict']}).")
    lines.extend(r.get("notes", []))
    return "\n".join(lines) + "\n"


#: How the summary marks an observable's verdict (within: unmarked).
VERDICT_MARK = {"within": "", "outside": "**", "unresolved": "?"}


def _count(row):
    replicas = row.get("replicas", 1)
    return "" if replicas is None or not np.isfinite(float(replicas)) else f"{int(replicas)}"


def _power_cell(row):
    value, err = row.get("power_residual", math.nan), row.get("power_residual_err", math.nan)
    if value is None or not np.isfinite(float(value)):
        return ""
    return f"{float(value):.1e} ± {float(err):.0e}"


def _observable_cell(row, name):
    text = f"{row[f'{name}_ratio']:.2f} ± {VERDICT_ERRORS * row[f'{name}_dev_err_ratio']:.2f}"
    mark = VERDICT_MARK.get(row.get(f"{name}_verdict"), "")
    return f"{mark}{text}{mark}" if mark == "**" else f"{text}{mark}"


def _spread_check(table):
    """Per observable the median, over rows with several replicas, of the
    spread's error of the mean over the one from the runs' own errors."""
    out = {}
    if "replicas" not in table:
        return out
    rows = table[(table["status"] == "ok") & (table["replicas"].astype(float) > 1)]
    for name in OBSERVABLES:
        ratio = rows[f"{name}_spread_err"].astype(float) / rows[f"{name}_err"].astype(float)
        ratio = ratio[np.isfinite(ratio)]
        if len(ratio):
            out[name] = float(np.median(ratio))
    return out
