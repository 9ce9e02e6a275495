"""Command line of the analysis steps the pipeline wires together.

    python -m analysis aggregate OUT.nc RUN.nc ...
    python -m analysis extrapolate RUNS.nc OUT.nc
    python -m analysis phi-j --alpha A [--configured-json J] --out OUT.nc RUN.nc ...
    python -m analysis merge-phi-j OUT.nc PHI_J.nc ...
    python -m analysis cost-table --plan JSON --reference REF.nc [REF2.nc ...] --standard-strain S \
        [--current JSON] --csv OUT.csv [--summary OUT.md]
    python -m analysis record-unstable --log RUN.log --out RUN.nc
    python -m analysis engine-speed BENCH.jsonl --command C --machine M --out SPEED.yaml
    python -m analysis compare --runs R.nc --extrapolations E.nc --phi-j P.nc \
        --scale NAME --csv OUT.csv --md OUT.md [--study STUDY.yaml]
    python -m analysis accuracy RUN.nc ... [--target NAME=ERR|NAME=PCT%] [--csv OUT.csv]
    python -m analysis error-per-strain RUN.nc|DIR ... --out ERRORS.yaml [--reference-N N] \
        [--max-rate G]
    python -m analysis replicas-check --N-large N --N N --csv OUT.csv --md OUT.md RUN.nc ...
    python -m analysis error-check --csv OUT.csv --nc OUT.nc --md OUT.md RUN.nc ...

Each prints a one-line error and exits 2 on bad input.
"""
import argparse
import sys

from . import aggregate as aggregation

def _aggregate(args):
    ds = aggregation.aggregate(args.runs)
    aggregation.write_runs(ds, args.out, args.command)
    print(f"aggregated {ds.sizes['run']} runs into {args.out}")


def _extrapolate(args):
    from .fits import EXTRAPOLATED, fit_dataset

    grid = aggregation.to_grid(aggregation.open_runs(args.runs, "extrapolate: runs file"))
    names = [name for name in EXTRAPOLATED if name in grid and f"{name}_err" in grid]
    fits = fit_dataset(grid, dim="gammadot", variables=names)
    fits.attrs["title"] = "shearjam: fits Q = Q0 + a gammadot^b at fixed alpha, phi, mu, N"
    aggregation.write(fits, args.out, args.command)
    print(f"extrapolated {', '.join(names)} into {args.out}")


def _phi_j(args):
    import json
    import math

    import numpy as np
    import xarray as xr

    from .jamming import jamming_dataset

    try:
        configured = {float(k): float(v) for k, v in json.loads(args.configured_json).items()}
    except (ValueError, TypeError, AttributeError) as error:
        raise ValueError(f"phi-j: --configured-json {args.configured_json!r} is not a JSON "
                         f"object of numbers keyed by alpha ({error})") from None
    try:
        alpha = float(args.alpha)
    except ValueError:
        raise ValueError(f"phi-j: --alpha {args.alpha!r} is not a number") from None
    if any(abs(alpha - k) < 1e-9 for k in configured):
        value = next(v for k, v in configured.items() if abs(alpha - k) < 1e-9)
        result = xr.Dataset(
            {"phi_J": ("alpha", [value]), "phi_J_err": ("alpha", [np.nan]),
             "q": ("alpha", [np.nan]), "q_err": ("alpha", [np.nan]),
             "method": ("alpha", np.array(["configured"], dtype=object)),
             "configured": ("alpha", [True]), "gammadot_lowest": ("alpha", [np.nan]),
             "gammadot_highest": ("alpha", [np.nan])}, coords={"alpha": [alpha]})
    else:
        if not args.runs:
            raise ValueError(f"phi-j: no runs given to determine phi_J at alpha = {alpha:g}")
        grid = aggregation.to_grid(aggregation.aggregate(args.runs))
        grid = grid.sel(mu=math.inf)
        grid = grid.isel(N=int(np.argmax(np.isfinite(grid["p"]).sum(
            [d for d in grid["p"].dims if d != "N"]).values)))
        result = jamming_dataset(grid[["p", "p_err"]], reference_alpha=1.0,
                                 configured=configured).sel(alpha=[alpha])
        # the shear rates behind the value (the comparison's regime gate, A5)
        p = grid["p"].sel(alpha=alpha, method="nearest")
        rates = grid["gammadot"].values[np.isfinite(p).any("phi").values]
        result["gammadot_lowest"] = ("alpha", [float(rates.min()) if rates.size else np.nan])
        result["gammadot_highest"] = ("alpha", [float(rates.max()) if rates.size else np.nan])
    # A determined value is rounded to the run grid (0.001); a configured one
    # is run as configured.
    used = result["phi_J"].values if bool(result["configured"].values[0]) \
        else np.round(result["phi_J"].values, 3)
    for end in ("lowest", "highest"):
        result[f"gammadot_{end}"].attrs = {
            "units": "1/t0", "long_name": f"{end} shear rate of the runs behind phi_J (nan: "
                                          "configured)"}
    result["phi_J_used"] = ("alpha", used)
    result["phi_J_used"].attrs = {"units": "1", "long_name": "phi_J used for runs (configured: "
                                  "as configured; determined: rounded to 0.001)"}
    result.attrs["title"] = f"shearjam: jamming density at alpha = {alpha:g}"
    aggregation.write(result, args.out, args.command)
    print(f"phi_J(alpha={alpha:g}) = {float(result['phi_J'].values[0]):.4f} "
          f"({result['method'].values[0]}) into {args.out}")


def _merge_phi_j(args):
    import xarray as xr

    parts = []
    for path in args.parts:
        part = aggregation.open_dataset(path, "merge-phi-j: phi_J file")
        if "phi_J" not in part or "alpha" not in part.dims:
            raise ValueError(f"merge-phi-j: {path} is not a phi_J file (no phi_J along "
                             f"alpha): make it with python -m analysis phi-j")
        parts.append(part)
    merged = xr.concat(parts, dim="alpha").sortby("alpha")
    merged.attrs.pop("history", None)  # the parts' own histories stay in the parts
    merged.attrs["title"] = "shearjam: jamming densities phi_J(alpha)"
    aggregation.write(merged, args.out, args.command)
    print(f"merged {len(parts)} phi_J values into {args.out}")


def _cost_table(args):
    import json

    from . import cost

    plan = json.loads(args.plan)
    current = json.loads(args.current) if args.current else None
    table = cost.cost_table(plan, args.reference, args.standard_strain, current)
    recommendation = cost.recommend(table, current)
    table.to_csv(args.csv, index=False)
    summary = cost.summary_markdown(table, recommendation)
    if args.summary:
        with open(args.summary, "w") as handle:
            handle.write(summary)
    print(summary)
    print(f"wrote {args.csv}")


def _record_unstable(args):
    from . import cost

    message = cost.record_unstable(args.log, args.out, command=args.command)
    print(f"recorded unstable run in {args.out}: {message}")


def _engine_speed(args):
    import yaml

    from . import cost

    size_lines = None
    if args.sizes:
        with open(args.sizes) as handle:
            size_lines = handle.readlines()
    with open(args.bench) as handle:
        document = cost.speed_document(handle, args.command, args.machine, size_lines,
                                       args.size_command)
    kept = _kept_thread_speedups(args.out)
    document.update(kept)
    header = ("# Measured engine speed: particle-steps per CPU second, one thread.\n"
              "# Used by the run-time estimates (workflow/rules/cluster.smk) and by\n"
              "# `snakemake estimate`. Regenerate (docs/performance.md):\n"
              "#   python -m analysis engine-speed BENCH.jsonl --command ... "
              "--machine ... --out THIS\n")
    text = header + yaml.safe_dump(document, sort_keys=False, width=100)
    with open(args.out, "w") as handle:
        handle.write(text)
    print(f"wrote {len(document['speeds'])} speeds into {args.out}")
    if kept:
        print(f"kept its {len(kept['thread_speedups'])} thread speed-ups, measured on "
              f"{kept.get('thread_machine', 'a machine it does not name')}; measure them "
              "again with python -m analysis thread-speedup (docs/performance.md)")


def _kept_thread_speedups(path):
    """The thread speed-ups (``thread_*`` keys) of the speed file at
    ``path``, if there is one: re-measuring the one-thread speeds keeps
    them, as ``thread-speedup`` keeps the one-thread speeds."""
    import os

    import yaml

    if not os.path.exists(path):
        return {}
    with open(path) as handle:
        previous = yaml.safe_load(handle) or {}
    if not isinstance(previous, dict) or "thread_speedups" not in previous:
        return {}
    return {key: previous[key] for key in ("thread_command", "thread_machine",
                                           "thread_speedups") if key in previous}


def _thread_speedup(args):
    import yaml

    from . import cost

    with open(args.bench) as handle:
        lines = handle.readlines()
    rows = cost.thread_speedups(lines)
    with open(args.speed_file) as handle:
        text = handle.read()
    header = "".join(line for line in text.splitlines(keepends=True) if line.startswith("#"))
    document = yaml.safe_load(text)
    document["thread_command"] = args.command
    document["thread_machine"] = args.machine
    document["thread_speedups"] = rows
    with open(args.speed_file, "w") as handle:
        handle.write(header + yaml.safe_dump(document, sort_keys=False, width=100))
    cost.load_speed(args.speed_file)
    print(f"wrote {len(rows)} thread speed-ups into {args.speed_file}")
    rounds = cost.thread_speedup_rounds(lines)
    waits = cost.thread_round_waits(lines)
    for row in rows:
        key = (row["alpha"], row["integrator"], row["N"], row["threads"])
        single = rounds[key]
        line = (f"  alpha {row['alpha']:g} {row['integrator']} N {row['N']}, "
                f"{row['threads']} threads: {row['speedup']:.3g} (single rounds "
                f"{min(single):.2f}-{max(single):.2f})")
        if max(single) > cost.THREAD_ROUND_SPREAD * min(single):
            line += (": the rounds differ by more than "
                     f"{cost.THREAD_ROUND_SPREAD - 1:.0%}, so the machine's speed changed "
                     "during the runs; measure again on a quiet machine "
                     "(docs/performance.md, \"Re-measuring the speed file\")")
        idle = [share for share in waits[key] if share is not None]
        waited = sum(share > cost.TEAM_WAIT_REPORTED for share in idle)
        if waited:
            line += (f"; in {waited} of {len(idle)} rounds a thread waited more than "
                     f"{cost.TEAM_WAIT_REPORTED:.0%} of its time at barriers (up to "
                     f"{max(idle):.0%}): another ran slower, or its block had less work")
        print(line)


def _compare(args):
    import os

    from . import compare, study

    reference = study.load(args.study)
    runs = aggregation.open_runs(args.runs, "compare: runs file")
    extrapolations = aggregation.open_dataset(args.extrapolations,
                                              "compare: extrapolations file")
    phi_J = aggregation.open_dataset(args.phi_j, "compare: phi_J file")
    data = compare.Datasets(runs, extrapolations, phi_J,
                            names=(args.runs, args.extrapolations, args.phi_j))
    rows = compare.compare(reference, data)
    text = compare.markdown(rows, args.scale, reference, data.rates, data.N,
                            inputs=[args.runs, args.extrapolations, args.phi_j])
    for path in (args.csv, args.md):
        folder = os.path.dirname(path) or "."
        if not os.path.isdir(folder):
            raise ValueError(f"compare: cannot write {path}: folder {folder} does not exist")
    tmp_csv, tmp_md = f"{args.csv}.tmp{os.getpid()}", f"{args.md}.tmp{os.getpid()}"
    try:
        compare.write_csv(rows, tmp_csv)
        with open(tmp_md, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp_csv, args.csv)
        os.replace(tmp_md, args.md)
    finally:
        for tmp in (tmp_csv, tmp_md):
            if os.path.exists(tmp):
                os.remove(tmp)
    print(f"compared {len(rows)} rows ({compare.summary(rows)}) into {args.csv} and "
          f"{args.md}")


def _accuracy(args):
    from . import accuracy

    targets = [accuracy.parse_target(text) for text in args.target]
    table = accuracy.accuracy_table(args.runs, targets)
    if targets:
        shown = table[table["observable"].isin([t.name for t in targets])]
    else:
        shown = table
    columns = [c for c in ("run", "kind", "observable", "value", "error", "production_strain",
                           "c", "c_0.25", "c_0.5", "reliable", "target_error",
                           "strain_for_target") if c in shown]
    print(shown[columns].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if args.csv:
        table.to_csv(args.csv, index=False)
        print(f"wrote {args.csv}")


def _error_per_strain(args):
    import yaml

    from . import accuracy

    import pathlib

    paths = []
    for given in args.runs:
        given = pathlib.Path(given)
        paths.extend(sorted(str(p) for p in given.rglob("*.nc")) if given.is_dir()
                     else [str(given)])
    document = accuracy.error_per_strain_document(paths, args.reference_N, args.max_rate,
                                                  args.command)
    header = ("# Measured one-run statistical errors (production strain 1) of every summary\n"
              "# observable, their N scaling and the strain by which they are reliable;\n"
              "# read by `snakemake estimate` and the cluster runtimes (docs/stopping.md,\n"
              "# \"Expected strains\"). Regenerate with the command below.\n")
    with open(args.out, "w") as handle:
        handle.write(header)
        yaml.safe_dump(document, handle, sort_keys=False, width=100)
    print(f"wrote the error per strain of {len(document['observables'])} observables from "
          f"{document['run_files']} run files into {args.out}")


def _replicas_check(args):
    from . import replicas

    table = aggregation.aggregate(args.runs)
    rows = replicas.check_table(table, args.N_large, args.N)
    if not len(rows):
        raise ValueError(f"replicas-check: no scene has runs at both N = {args.N_large} and "
                         f"N = {args.N}")
    rows.to_csv(args.csv, index=False)
    with open(args.md, "w") as handle:
        handle.write(replicas.check_markdown(rows, args.N_large, args.N, args.command))
    counts = rows["verdict"].value_counts().to_dict()
    print(f"replicas check: {len(rows)} comparisons, " + ", ".join(
        f"{n} {v}" for v, n in sorted(counts.items())) + f"; wrote {args.csv} and {args.md}")


def _error_check(args):
    from . import spread

    rows = spread.spread_table(args.runs)
    if not len(rows):
        raise ValueError("error-check: no scene has a run of the check's observables")
    spread.write_table(rows, args.csv, args.nc, args.md, args.command,
                       spread.halves(args.runs))
    print(f"error check: {rows[['alpha', 'phi', 'gammadot', 'N']].drop_duplicates().shape[0]} "
          f"scenes, {len(rows)} rows; median ratio blocking "
          f"{rows['ratio_blocking'].median():.2f}, gamma {rows['ratio_gamma'].median():.2f}; "
          f"wrote {args.csv}, {args.nc} and {args.md}")


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m analysis")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("aggregate", help="stack run files into one dataset")
    p.add_argument("out", help="the set of runs to write (netCDF, on a grid over alpha, phi, "
                        "gammadot, mu, N)")
    p.add_argument("runs", nargs="+", help="run files of python -m engine run")
    p.set_defaults(handler=_aggregate)
    p = sub.add_parser("extrapolate", help="fit Q0 + a gammadot^b for every quantity")
    p.add_argument("runs", help="an aggregate of runs (python -m analysis aggregate)")
    p.add_argument("out", help="the fits to write (netCDF over alpha, phi, mu, N)")
    p.set_defaults(handler=_extrapolate)
    p = sub.add_parser("phi-j", help="phi_J at one alpha: configured or from runs")
    p.add_argument("--alpha", required=True, help="the aspect ratio")
    p.add_argument("--configured-json", default="{}",
                   help='configured values, e.g. \'{"1.0": 0.648}\'')
    p.add_argument("--out", required=True, help="the phi_J file to write (netCDF)")
    p.add_argument("runs", nargs="*",
                   help="run files of the density scan (none if phi_J is configured)")
    p.set_defaults(handler=_phi_j)
    p = sub.add_parser("merge-phi-j", help="concatenate phi_J files along alpha")
    p.add_argument("out", help="the merged file to write (netCDF)")
    p.add_argument("parts", nargs="+", help="phi_J files of python -m analysis phi-j")
    p.set_defaults(handler=_merge_phi_j)
    p = sub.add_parser("cost-table", help="the cost-accuracy study's table and summary")
    p.add_argument("--plan", required=True,
                   help="JSON list of {series, value, paths, settings}")
    p.add_argument("--reference", required=True, nargs="+",
                   help="the reference run file (its replicas: several)")
    p.add_argument("--standard-strain", type=float, required=True,
                   help="production strain of the scale's standard runs")
    p.add_argument("--current", default=None,
                   help="JSON of the scale's dt, integrator, contact_tolerance")
    p.add_argument("--csv", required=True, help="the table to write (CSV)")
    p.add_argument("--summary", default=None, help="markdown summary file")
    p.set_defaults(handler=_cost_table)
    p = sub.add_parser("record-unstable",
                       help="mark a run that the engine stopped as unstable (exit 3)")
    p.add_argument("--log", required=True, help="the run's log with the engine's message")
    p.add_argument("--out", required=True, help="the marker file to write in place of "
                                                "the run's output")
    p.set_defaults(handler=_record_unstable)
    p = sub.add_parser("engine-speed", help="speed table (YAML) from engine bench output")
    p.add_argument("bench", help="JSON lines of python -m engine bench")
    p.add_argument("--command", required=True, help="the bench command that was run")
    p.add_argument("--machine", required=True, help="where it ran (CPU, threads)")
    p.add_argument("--out", required=True, help="the speed file to write (YAML)")
    p.add_argument("--sizes", default=None, metavar="SIZES.jsonl",
                   help="bench lines at several N under one short warm-up: adds a row "
                        "per other N, the main speed times the measured ratio")
    p.add_argument("--size-command", default=None, help="the bench command of --sizes")
    p.set_defaults(handler=_engine_speed)
    p = sub.add_parser("thread-speedup",
                       help="add measured speed-ups of several threads to a speed file")
    p.add_argument("bench", help="JSON lines of python -m engine bench at one and at several "
                                 "threads, from one run")
    p.add_argument("--command", required=True, help="the bench command that was run")
    p.add_argument("--machine", required=True, help="where it ran (CPU)")
    p.add_argument("--speed-file", required=True,
                   help="the speed file to update (workflow/engine_speed.yaml)")
    p.set_defaults(handler=_thread_speedup)
    p = sub.add_parser("compare", help="our results against the study's reported values "
                                       "and trends (analysis/study.yaml)")
    p.add_argument("--runs", required=True, help="runs.nc, the set of every run (python -m analysis aggregate)")
    p.add_argument("--extrapolations", required=True,
                   help="extrapolations.nc, the fits Q0 + a gammadot^b")
    p.add_argument("--phi-j", required=True, help="phi_J.nc, phi_J of every alpha")
    p.add_argument("--scale", required=True, help="name of the scale (for the header)")
    p.add_argument("--csv", required=True, help="the table to write (CSV)")
    p.add_argument("--md", required=True, help="the table to write (Markdown)")
    p.add_argument("--study", default=None,
                   help="the study's values and tests (default: the packaged "
                        "analysis/study.yaml)")
    p.set_defaults(handler=_compare)
    p = sub.add_parser("accuracy", help="error per strain c (err ~ c / sqrt(strain)) of "
                                        "each observable of run files (docs/stopping.md)")
    p.add_argument("runs", nargs="+", help="run files (netCDF) of python -m engine run")
    p.add_argument("--target", action="append", default=[],
                   help="NAME=ERROR (absolute) or NAME=PERCENT%% (relative): print the "
                        "strain that error needs, for this observable only (repeatable)")
    p.add_argument("--csv", default=None, help="write the whole table here (CSV)")
    p.set_defaults(handler=_accuracy)
    p = sub.add_parser("error-per-strain",
                       help="the one-run error at strain 1 of every observable, its N "
                            "scaling and reliability strain, as YAML (docs/stopping.md)")
    p.add_argument("runs", nargs="+", help="run files (netCDF) of python -m engine run, or "
                                           "folders of them (every *.nc below)")
    p.add_argument("--out", required=True, help="the YAML file to write")
    p.add_argument("--reference-N", type=int, default=1024,
                   help="the N the errors are scaled to (default 1024)")
    p.add_argument("--max-rate", type=float, default=1e-4,
                   help="errors and reliability from the runs at gammadot <= this "
                        "(default 1e-4, the top of the study's rates)")
    p.set_defaults(handler=_error_per_strain)
    p = sub.add_parser("replicas-check",
                       help="runs at N_large against the ensemble of replicas at N on the "
                            "same scenes (analysis/replicas.py)")
    p.add_argument("runs", nargs="+", help="run files: one at N_large and the replicas at N "
                                           "of each scene")
    p.add_argument("--N-large", type=int, required=True, help="particles of the large runs")
    p.add_argument("--N", type=int, required=True, help="particles of the replicas")
    p.add_argument("--csv", required=True, help="the table to write (CSV)")
    p.add_argument("--md", required=True, help="the table to write (Markdown)")
    p.set_defaults(handler=_replicas_check)
    p = sub.add_parser("error-check",
                       help="the spread of K seeds of each scene against the errors each run "
                            "reports, old and new (analysis/spread.py)")
    p.add_argument("runs", nargs="+", help="run files: at least 3 replicas of each scene")
    p.add_argument("--csv", required=True, help="the table to write (CSV)")
    p.add_argument("--nc", required=True, help="the table to write (netCDF)")
    p.add_argument("--md", required=True, help="the table to write (Markdown)")
    p.set_defaults(handler=_error_check)
    args = parser.parse_args(argv)
    args.command = aggregation.command_line(
        ["python -m analysis", *(sys.argv[1:] if argv is None else argv)])
    try:
        args.handler(args)
    except (ValueError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
