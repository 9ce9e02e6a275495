"""Benchmark (not a test): the transient after a step down the shear-rate
ladder, which decides how much warm-up a chained run needs.

    .venv/bin/python tests/chained_warmup_bench.py run --out DIR --seed 1
    .venv/bin/python tests/chained_warmup_bench.py report DIR

``run`` prepares one chain of one seed: a fresh start at the top rate
(``--rates``' first, warm-up ``--fresh-warmup``, then ``--strain``), then
each lower rate started from the previous rate's final state (``init_from``,
velocities rescaled) with **no** warm-up, sampled every ``--interval`` for
``--strain``. Every run is an ordinary run file (``DIR/seed~S/gammadot~R.nc``).

``report`` reads every chained file below DIR and prints, for ``p``,
``sigma`` and ``wz`` and each step of the ladder, the step response: the
mean over the chains of the series in bins of strain since the rate change,
relative to the mean of the same run's tail (strain ``--tail`` on, taken as
the steady state); the bias that a warm-up ``w`` leaves in the mean of a
production of strain 1 (the response integrated from ``w`` to the tail),
for the warm-ups asked (``--warmups``); and the relative error of a mean
over strain 1 at this N, to compare it with. docs/stopping.md, "The chained
warm-up at the study's rates".
"""
import argparse
import json
import math
from pathlib import Path

import numpy as np

SERIES = ("p", "sigma", "wz")


def run_chain(args):
    from engine import Scene, run

    folder = Path(args.out) / f"seed~{args.seed}"
    folder.mkdir(parents=True, exist_ok=True)
    previous = None
    for k, rate in enumerate(args.rates):
        scene = Scene(N=args.N, alpha=args.alpha, phi=args.phi, gammadot=rate, dt=0.1,
                      integrator="heun", contact_tolerance=1e-10, seed=args.seed)
        out = folder / f"gammadot~{rate:.0e}.nc"
        fresh = previous is None
        spec = run.RunSpec(warmup_strain=args.fresh_warmup if fresh else 0.0,
                           strain=args.strain, sample_interval=args.interval,
                           measure=("stress", "velocity"))
        if not out.exists():
            outcome = run.execute(scene, spec, out, run.RunOptions(init_from=previous))
            print(json.dumps({"seed": args.seed, "gammadot": rate, "fresh": fresh,
                              "wall_time": round(outcome.attrs["wall_time"], 1)}),
                  flush=True)
        previous = out


def _tail_mean_and_error(x):
    from timeseries.errors import estimate

    value, error, _, reliable = estimate(lambda mean: mean, [x])
    return value, error, reliable


def report(args):
    import xarray as xr

    chained = []
    for path in sorted(Path(args.folder).glob("seed~*/gammadot~*.nc")):
        with xr.open_dataset(path, engine="netcdf4") as ds:
            if "init_from_gammadot" not in ds.attrs:
                continue
            chained.append({"gammadot": float(ds.attrs["gammadot"]),
                            "from": float(ds.attrs["init_from_gammadot"]),
                            "strain": ds["strain"].values - float(ds.attrs["start_strain"]),
                            **{name: ds[f"{name}_series"].values for name in SERIES}})
    edges = np.arange(0.0, args.tail + 1e-9, args.bin)
    for name in SERIES:
        rows = {}
        for chain in chained:
            x, s = chain[name], chain["strain"]
            mean, error, reliable = _tail_mean_and_error(x[s > args.tail])
            # the error of a mean over strain 1 (errors fall as 1/sqrt(strain))
            sigma_1 = error * math.sqrt(s[-1] - args.tail)
            deviation = [(float(np.mean(x[(s > a) & (s <= b)])) - mean) / abs(mean)
                         for a, b in zip(edges[:-1], edges[1:])]
            # what a warm-up w leaves in the mean of a production of strain 1:
            # the deviation integrated from w to the tail (none after it)
            bias = {f"{w:g}": sum(d * args.bin for d, a in zip(deviation, edges)
                                  if a >= w - 1e-9) for w in args.warmups}
            rows.setdefault(f"{chain['from']:.0e}->{chain['gammadot']:.0e}", []).append(
                {"deviation": deviation, "bias": bias,
                 "sigma_1": sigma_1 / abs(mean), "reliable": bool(reliable)})
        for step, group in rows.items():
            deviation = np.array([g["deviation"] for g in group])
            spread = deviation.std(axis=0, ddof=1) / math.sqrt(len(group)) \
                if len(group) > 1 else np.full(deviation.shape[1], np.nan)
            bias = {w: [g["bias"][w] for g in group] for w in group[0]["bias"]}
            print(json.dumps({
                "series": name, "step": step, "chains": len(group),
                "bin_strain": args.bin, "tail_from": args.tail,
                "relative_deviation_by_bin": [round(v, 4) for v in deviation.mean(axis=0)],
                "its_error": [round(v, 4) for v in spread],
                "relative_bias_of_strain_1_by_warmup": {
                    w: [round(float(np.mean(v)), 5),
                        round(float(np.std(v, ddof=1) / math.sqrt(len(v))), 5)
                        if len(v) > 1 else None] for w, v in bias.items()},
                "relative_sigma_1_N": round(float(np.mean([g["sigma_1"] for g in group])), 5),
                "tail_errors_reliable": sum(g["reliable"] for g in group)}), flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--out", required=True)
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--N", type=int, default=1024)
    r.add_argument("--alpha", type=float, default=1.02)
    r.add_argument("--phi", type=float, default=0.652)
    r.add_argument("--rates", type=float, nargs="+", default=[1e-4, 5e-5, 2e-5, 1e-5])
    r.add_argument("--fresh-warmup", type=float, default=0.5)
    r.add_argument("--strain", type=float, default=0.6)
    r.add_argument("--interval", type=float, default=0.01)
    p = sub.add_parser("report")
    p.add_argument("folder")
    p.add_argument("--tail", type=float, default=0.3)
    p.add_argument("--bin", type=float, default=0.05)
    p.add_argument("--warmups", type=float, nargs="+", default=[0.0, 0.1, 0.2])
    args = parser.parse_args()
    run_chain(args) if args.command == "run" else report(args)


if __name__ == "__main__":
    main()
