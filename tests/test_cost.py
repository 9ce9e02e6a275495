"""The cost model and the cost–accuracy study (analysis/cost.py,
figures/cost.py): the speed table and estimate against hand computations, the
study's table and choice of defaults on synthetic run files with known
deviations, the unstable marker, the figure, the command lines, and the CPU
time the engine records."""
import json
import math
import subprocess
import sys

import matplotlib
import numpy as np
import pandas as pd
import pytest
import xarray as xr

matplotlib.use("Agg")

from analysis import cost  # noqa: E402

OBS = cost.OBSERVABLES
SPEED = cost.EngineSpeed(((1.0, "heun", 4e6), (1.02, "heun", 1e6), (2.0, "heun", 5e5),
                          (1.0, "verlet", 8e6), (1.02, "verlet", 2e6)))


# ---------------------------------------------------------------- speed model

def test_speed_spheres_and_spheroids_interpolated_in_alpha():
    assert SPEED.speed(1.0, "heun") == 4e6
    assert SPEED.speed(1.02, "heun") == 1e6
    assert SPEED.speed(1.51, "heun") == pytest.approx(7.5e5)  # halfway 1.02 .. 2.0
    assert SPEED.speed(2.5, "heun") == 5e5  # clamped
    assert SPEED.speed(1.01, "heun") == 1e6  # clamped below; spheres do not count
    assert SPEED.speed(2.0, "verlet") == 2e6


def test_speed_depends_on_N_through_measured_size_factors():
    # spheres: 4e6 at N 1024, 2e6 at 65536; spheroids: 1e6 and 5e5 at 1024
    # (alpha 1.02, 2.0), only alpha 1.02 at 8192 (9e5) and 65536 (8e5)
    speed = cost.EngineSpeed(((1.0, "heun", 4e6, 1024), (1.0, "heun", 2e6, 65536),
                              (1.02, "heun", 1e6, 1024), (2.0, "heun", 5e5, 1024),
                              (1.02, "heun", 9e5, 8192), (1.02, "heun", 8e5, 65536)))
    assert speed.reference_N(1.5, "heun") == 1024  # the most aspect ratios
    assert speed.speed(1.0, "heun", 1024) == 4e6
    assert speed.speed(1.0, "heun", 65536) == pytest.approx(2e6)
    assert speed.speed(1.0, "heun", 8192) == pytest.approx(4e6 * 0.75)  # midway in log N
    assert speed.speed(1.0, "heun", 1 << 20) == pytest.approx(2e6)  # constant beyond
    assert speed.speed(1.0, "heun", 100) == 4e6
    # one factor for every spheroid: alpha 2.0 at 65536 slows as 1.02 does
    assert speed.speed(2.0, "heun", 65536) == pytest.approx(5e5 * 0.8)
    assert speed.speed(1.51, "heun", 8192) == pytest.approx(7.5e5 * 0.9)  # halfway in alpha
    assert speed.speed(1.02, "heun") == 1e6  # no N: the reference size
    assert speed.run_seconds(2.0, 65536, 1e-4, 0.1, "heun", 0.5, 1.0) == pytest.approx(
        150000 * 65536 / 4e5)
    assert speed.sizes() == [1024, 8192, 65536]


def test_thread_speedups_shorten_the_wall_time_of_a_run():
    """A run on n threads takes its one-thread time over the measured
    speed-up (spheres and spheroids apart, interpolated in alpha); a thread
    count that was not measured is an error, one thread always works."""
    speed = cost.EngineSpeed(SPEED.rows, speedups=((1.0, "heun", 2, 0.8), (1.02, "heun", 2, 1.4),
                                                   (2.0, "heun", 2, 1.6)))
    assert speed.speedup(1.0, "heun", 1) == 1.0
    assert speed.speedup(1.0, "heun", 2) == 0.8
    assert speed.speedup(1.51, "heun", 2) == pytest.approx(1.5)
    assert speed.speedup(1.5, "heun", 4) is None
    one = speed.run_seconds(1.51, 1024, 1e-4, 0.1, "heun", 0.5, 1.0)
    assert speed.run_seconds(1.51, 1024, 1e-4, 0.1, "heun", 0.5, 1.0, 2) == pytest.approx(
        one / 1.5)
    with pytest.raises(cost.CostError, match="no measured speed-up of 4 threads"):
        speed.run_seconds(1.51, 1024, 1e-4, 0.1, "heun", 0.5, 1.0, 4)


def test_thread_speedups_from_bench_lines_and_the_speed_file(tmp_path):
    lines = [json.dumps({"alpha": a, "integrator": "heun", "N": 1024, "threads": t,
                         "particle_steps_per_second": v})
             for a, t, v in ((1.0, 1, 4e6), (1.0, 2, 3e6), (1.02, 1, 1e6), (1.02, 2, 1.4e6),
                             (1.02, 2, 1.6e6), (2.0, 2, 9e5))] + ["not json"]
    rows = cost.thread_speedups(lines)
    assert rows == [{"alpha": 1.0, "integrator": "heun", "N": 1024, "threads": 2,
                     "speedup": 0.75},
                    {"alpha": 1.02, "integrator": "heun", "N": 1024, "threads": 2,
                     "speedup": 1.5}]           # alpha 2.0 has no one-thread line
    with pytest.raises(cost.CostError, match="no .* measured at one thread and at several"):
        cost.thread_speedups(lines[-2:])
    path = tmp_path / "speed.yaml"
    path.write_text("speeds: [{alpha: 1.02, integrator: heun, N: 1024, "
                    "particle_steps_per_second: 1.0e6}]\n"
                    "thread_speedups: [{alpha: 1.02, integrator: heun, N: 1024, threads: 2, "
                    "speedup: 1.5}]\n")
    assert cost.load_speed(path).speedup(1.02, "heun", 2) == 1.5
    path.write_text(path.read_text().replace("threads: 2", "threads: 1"))
    with pytest.raises(cost.CostError, match="thread speed-up that is not of >= 2 threads"):
        cost.load_speed(path)


def test_measuring_one_thread_again_keeps_the_thread_speedups(tmp_path, capsys):
    """``engine-speed --out`` over an existing speed file keeps its thread
    speed-ups (and says so); the one-thread rows are the new ones."""
    from analysis.__main__ import main

    def bench(speed):
        path = tmp_path / "bench.jsonl"
        path.write_text("\n".join(json.dumps({"alpha": a, "integrator": "heun", "N": 1024,
                                              "threads": t, "particle_steps_per_second": v})
                                  for a, t, v in ((1.0, 1, speed), (1.0, 2, 1.5 * speed),
                                                  (2.0, 1, speed / 4), (2.0, 2, speed / 2)))
                        + "\n")
        return str(path)

    out = tmp_path / "speed.yaml"
    main(["engine-speed", bench(4e6), "--command", "c", "--machine", "m", "--out", str(out)])
    assert "thread speed-ups" not in capsys.readouterr().out
    main(["thread-speedup", bench(4e6), "--command", "t", "--machine", "two threads here",
          "--speed-file", str(out)])
    main(["engine-speed", bench(8e6), "--command", "c", "--machine", "m", "--out", str(out)])
    assert "kept its 2 thread speed-ups, measured on two threads here" in \
        capsys.readouterr().out
    speed = cost.load_speed(out)
    assert speed.speed(1.0, "heun") == 8e6
    assert speed.speedup(1.0, "heun", 2) == 1.5 and speed.speedup(2.0, "heun", 2) == 2.0


def test_thread_rounds_are_paired_in_order_and_a_changing_machine_is_reported(
        tmp_path, capsys):
    from analysis.__main__ import main

    speeds = ((1, 4e6), (2, 6e6), (1, 4e6), (2, 7e6), (1, 5e6), (2, 4e6))
    lines = [json.dumps({"alpha": 1.02, "integrator": "heun", "N": 1024, "threads": t,
                         "particle_steps_per_second": v}) for t, v in speeds]
    assert cost.thread_speedup_rounds(lines) == {
        (1.02, "heun", 1024, 2): [pytest.approx(1.5), pytest.approx(1.75),
                                   pytest.approx(0.8)]}
    bench = tmp_path / "threads.jsonl"
    out = tmp_path / "speed.yaml"
    out.write_text("speeds: [{alpha: 1.02, integrator: heun, N: 1024, "
                   "particle_steps_per_second: 1.0e6}]\n")
    bench.write_text("\n".join(lines) + "\n")
    main(["thread-speedup", str(bench), "--command", "c", "--machine", "m",
          "--speed-file", str(out)])
    printed = capsys.readouterr().out
    assert "single rounds 0.80-1.75" in printed and "machine's speed changed" in printed
    steady = [json.dumps({"alpha": 1.02, "integrator": "heun", "N": 1024, "threads": t,
                          "particle_steps_per_second": v})
              for t, v in ((1, 4e6), (2, 6e6), (1, 4e6), (2, 6.4e6))]
    bench.write_text("\n".join(steady) + "\n")
    main(["thread-speedup", str(bench), "--command", "c", "--machine", "m",
          "--speed-file", str(out)])
    printed = capsys.readouterr().out
    assert "single rounds 1.50-1.60" in printed and "changed" not in printed


def test_speed_rows_without_N_take_the_context_N():
    speed = cost.EngineSpeed(((1.0, "heun", 4e6),), {"context": {"N": 2048}})
    assert speed.rows == ((1.0, "heun", 4e6, 2048),)
    assert speed.speed(1.0, "heun", 65536) == 4e6  # one size: independent of N


def test_speed_missing_integrator_is_refused():
    speed = cost.EngineSpeed(((1.0, "heun", 4e6),))
    with pytest.raises(cost.CostError, match="spheroids with the heun"):
        speed.speed(1.5, "heun")
    with pytest.raises(cost.CostError, match="verlet"):
        speed.speed(1.0, "verlet")


def test_run_seconds_and_expected_minutes_by_hand():
    # 1024 particles, strain 1.5 at gammadot 1e-4 and dt 0.1: 150000 steps
    seconds = SPEED.run_seconds(1.02, 1024, 1e-4, 0.1, "heun", 0.5, 1.0)
    assert seconds == pytest.approx(150000 * 1024 / 1e6)
    assert cost.expected_minutes(seconds) == math.ceil(1.5 * seconds / 60 + 1)
    assert cost.expected_minutes(0.0) == 1


def test_speed_table_from_bench_lines_round_trips(tmp_path):
    lines = [json.dumps({"alpha": a, "integrator": i, "particle_steps_per_second": s,
                         "N": 1024, "threads": 1})
             for a, i, s in [(1.0, "heun", 3e6), (1.02, "heun", 1e6), (1.02, "heun", 2e6),
                             (1.02, "verlet", 4e6)]]
    document = cost.speed_document(["noise\n"] + lines, "bench ...", "test machine")
    import yaml

    path = tmp_path / "speed.yaml"
    path.write_text(yaml.safe_dump(document))
    speed = cost.load_speed(path)
    assert speed.speed(1.02, "heun") == pytest.approx(1.5e6)  # mean of repeats
    assert speed.speed(1.02, "verlet") == 4e6
    assert {r["N"] for r in document["speeds"]} == {1024}
    assert speed.source["machine"] == "test machine"
    with pytest.raises(cost.CostError):
        cost.speed_document(["not json"], "c", "m")


def test_speed_rows_at_other_sizes_scale_the_steady_speed_by_the_measured_ratio():
    main = [json.dumps({"alpha": a, "integrator": "heun", "particle_steps_per_second": v,
                        "N": 1024, "threads": 1}) for a, v in [(1.0, 6e6), (2.0, 1e6)]]
    # short warm-up at three sizes (and a two-thread line, not part of the table)
    sizes = [json.dumps({"alpha": a, "integrator": "heun", "particle_steps_per_second": v,
                         "N": n, "threads": 1})
             for a, n, v in [(1.0, 1024, 8e6), (1.0, 65536, 4e6), (2.0, 1024, 1.5e6),
                             (2.0, 65536, 1.2e6), (2.0, 8192, 1.5e6)]]
    sizes.append(json.dumps({"alpha": 1.0, "integrator": "heun", "N": 65536,
                             "particle_steps_per_second": 9e9, "threads": 2}))
    document = cost.speed_document(main, "bench", "m", sizes, "bench --N ...")
    rows = {(r["alpha"], r["N"]): r for r in document["speeds"]}
    assert rows[(1.0, 65536)]["particle_steps_per_second"] == pytest.approx(3e6)  # 6e6 x 1/2
    assert rows[(1.0, 65536)]["size_ratio"] == pytest.approx(0.5)
    assert rows[(2.0, 65536)]["particle_steps_per_second"] == pytest.approx(8e5)
    assert rows[(2.0, 8192)]["particle_steps_per_second"] == pytest.approx(1e6)
    assert rows[(1.0, 1024)]["particle_steps_per_second"] == 6e6  # the steady speed itself
    speed = cost.EngineSpeed(tuple((r["alpha"], r["integrator"],
                                    r["particle_steps_per_second"], r["N"])
                                   for r in document["speeds"]))
    assert speed.size_factor(1.0, "heun", 65536) == pytest.approx(0.5)
    with pytest.raises(cost.CostError, match="share no"):
        cost.speed_document(main, "b", "m", [sizes[1]], "c")


def test_the_repository_speed_table_loads():
    from pathlib import Path

    speed = cost.load_speed(Path(__file__).resolve().parent.parent / "workflow"
                            / "engine_speed.yaml")
    for integrator in ("heun", "verlet"):
        assert speed.speed(1.0, integrator) > speed.speed(1.02, integrator) > 0
    assert "command" in speed.source and "machine" in speed.source


# ---------------------------------------------------------------- estimate

def test_estimate_counts_shared_runs_once():
    a = {"path": "a", "alpha": 1.0, "N": 100, "gammadot": 1e-2, "dt": 0.1,
         "integrator": "heun", "warmup_strain": 0.5, "strain": 1.5}
    b = dict(a, path="b", alpha=1.02)
    c = dict(a, path="c", alpha=1.02, gammadot=1e-3, integrator="verlet")
    table = cost.estimate({"one": [a, b], "two": [b, c, c]}, SPEED)
    seconds = {"a": 2000 * 100 / 4e6, "b": 2000 * 100 / 1e6, "c": 20000 * 100 / 2e6}
    rows = table.set_index("target")
    assert list(table["target"]) == ["one", "two", "total"]
    assert rows.loc["one", "runs"] == 2 and rows.loc["two", "runs"] == 2
    assert rows.loc["total", "runs"] == 3
    assert rows.loc["one", "cpu_hours"] == pytest.approx((seconds["a"] + seconds["b"]) / 3600)
    assert rows.loc["two", "cpu_hours"] == pytest.approx((seconds["b"] + seconds["c"]) / 3600)
    assert rows.loc["total", "cpu_hours"] == pytest.approx(sum(seconds.values()) / 3600)
    assert rows.loc["total", "particle_steps"] == pytest.approx((2000 + 2000 + 20000) * 100)
    assert rows.loc["two", "longest_run_hours"] == pytest.approx(seconds["c"] / 3600)
    text = cost.format_estimate(table, "test", SPEED, ["an assumption"])
    assert "total" in text and "Assumption: an assumption" in text
    assert f"{sum(seconds.values()) / 3600:.4g}" in text


# ---------------------------------------------------------------- the study

REFERENCE = {"dt": 0.0125, "integrator": "heun", "contact_tolerance": 1e-12,
             "production_strain": 8.0, "N": 256}
TRUE = {"p": 0.01, "v_over_w": 0.3, "W": 1.2, "frac_T": 1.5, "frac_X": -0.8, "frac_R": 0.3}
SIGMA1 = {name: 0.02 * abs(v) for name, v in TRUE.items()}  # error at strain 1


#: Replicas of each setting in the synthetic study, and their offsets (in
#: units of one run's error; mean 0, so a setting's mean is its shift).
REPLICAS = 4
JITTER = (0.5, -0.5, 0.25, -0.25)


def write_run(path, shift=0.0, strain=8.0, cpu_per_step=1e-3, jitter=0.0, err_scale=1.0,
              **settings):
    """A synthetic run file: every observable at TRUE * (1 + shift) + jitter
    times its error, with the error err_scale SIGMA1 / sqrt(strain), and CPU
    times for its steps."""
    attrs = dict(REFERENCE, gammadot=1e-2, warmup_strain=0.5, **settings)
    attrs["production_strain"] = strain
    steps = (0.5 + strain) / (attrs["gammadot"] * attrs["dt"])
    attrs.update(steps=steps, stepping_cpu_time=steps * cpu_per_step,
                 cpu_time=steps * cpu_per_step + 1.0, wall_time=1.0)
    data = {}
    for name, value in TRUE.items():
        err = err_scale * SIGMA1[name] / math.sqrt(strain)
        data[name] = ((), value * (1 + shift) + jitter * err)
        data[f"{name}_err"] = ((), err)
    # the power balance's residual grows with the time step
    data.update(power_in=((), 2.0), power_in_err=((), 0.02),
                power_balance=((), 0.1 * attrs["dt"] ** 2), power_balance_err=((), 1e-4))
    path.parent.mkdir(parents=True, exist_ok=True)
    xr.Dataset(data, attrs=attrs).to_netcdf(path, engine="netcdf4")
    return str(path)


def write_replicas(stem, shift=0.0, **kw):
    """REPLICAS run files of one setting (offsets JITTER): their paths."""
    return [write_run(stem.parent / f"{stem.name}-seed{k}.nc", shift=shift, jitter=j, **kw)
            for k, j in enumerate(JITTER[:REPLICAS])]


@pytest.fixture()
def study(tmp_path):
    """A study with known answers, 4 replicas of strain 8 per setting (the
    deviation's error is sqrt(2 / 32) = 0.25 sigma_std: a verdict needs
    |dev| within 0.5 sigma_std of the threshold). Shifts in units of
    sigma_std = 0.02 relative: heun 0.4 (dt / 0.1)^2 (0.1 within at 0.4,
    0.2 outside at 1.6), verlet 0.2 (dt / 0.1)^2 and cheaper per strain,
    unstable at 0.2; tolerance 1e-4 outside (2.5), 1e-6 unresolved (0.8);
    N = 128 outside (2), N = 512 within (0.3). The strain series (one run
    each) follows err ~ strain^-1/2. The standard run has strain 1."""
    ref = write_replicas(tmp_path / "ref")
    plan = []

    def add(series, value, shift=0.0, unstable=False, **kw):
        stem = tmp_path / f"{series}-{value}"
        if unstable:
            log = tmp_path / f"{series}-{value}.log"
            log.write_text("error: numerical instability: particles move 0.3 per step "
                           "(limit 0.1) by step 10 (strain 0.01); the time step dt = "
                           f"{value} is too large for this scene, reduce it\n")
            paths = [str(stem.parent / f"{stem.name}-seed{k}.nc") for k in range(REPLICAS)]
            for path in paths:
                cost.record_unstable(log, path)
        elif series == "strain":
            paths = [write_run(stem.parent / f"{stem.name}.nc", **kw)]
        else:
            paths = write_replicas(stem, shift=shift, **kw)
        settings = dict(dt=REFERENCE["dt"], integrator="heun",
                        contact_tolerance=REFERENCE["contact_tolerance"],
                        strain=8.0, N=256)
        settings.update({k: v for k, v in kw.items() if k != "cpu_per_step"})
        plan.append({"series": series, "value": str(value), "paths": paths,
                     "settings": settings})

    for dt in (0.025, 0.05, 0.1, 0.2):
        add("dt-heun", dt, shift=0.02 * 0.4 * (dt / 0.1) ** 2, dt=dt, cpu_per_step=1e-3)
    for dt in (0.025, 0.05, 0.1):
        add("dt-verlet", dt, shift=0.02 * 0.2 * (dt / 0.1) ** 2, dt=dt,
            integrator="verlet", cpu_per_step=0.6e-3)
    add("dt-verlet", 0.2, unstable=True, dt=0.2, integrator="verlet")
    for tol, shift in ((1e-4, 0.05), (1e-6, 0.016), (1e-8, 0.0), (1e-10, 0.0)):
        add("tolerance", tol, shift=shift, contact_tolerance=tol)
    for strain in (0.25, 0.5, 1.0, 2.0):
        add("strain", strain, strain=strain)
    add("N", 128, shift=0.04, N=128)
    plan.append({"series": "N", "value": "256", "paths": ref, "settings": {}})
    add("N", 512, shift=0.006, N=512)
    return plan, ref


def test_table_deviations_errors_and_threshold(study):
    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=1.0)
    assert set(table["series"]) == {"reference", "standard", *cost.SERIES}
    standard = table[table["kind"] == "threshold"].iloc[0]
    for name in OBS:  # err * sqrt(strain / 1) = SIGMA1 for every strain
        assert standard[f"{name}_error"] == pytest.approx(SIGMA1[name])
    row = table[(table["series"] == "tolerance") & (table["value"] == "0.0001")].iloc[0]
    for name in OBS:
        assert row[f"{name}_dev"] == pytest.approx(0.05 * TRUE[name])
        assert row[f"{name}_error"] == pytest.approx(0.05 * abs(TRUE[name]))
        assert row[f"{name}_dev_err"] == pytest.approx(
            math.sqrt(2) * SIGMA1[name] / math.sqrt(8 * REPLICAS))
        assert row[f"{name}_ratio"] == pytest.approx(2.5)
        assert row[f"{name}_verdict"] == "outside"
    assert not row["within"] and row["verdict"] == "outside" and row["replicas"] == 4
    strain = table[(table["series"] == "strain") & (table["value"] == "0.25")].iloc[0]
    assert strain["kind"] == "statistical"
    assert strain["p_error"] == pytest.approx(SIGMA1["p"] * 2)  # its own error
    assert strain["p_ratio"] == pytest.approx(2.0)
    same = table[(table["series"] == "N") & (table["value"] == "256")].iloc[0]
    assert same["p_dev"] == 0 and same["within"]
    unstable = table[table["status"] == "unstable"].iloc[0]
    assert unstable["series"] == "dt-verlet" and unstable["dt"] == 0.2
    assert "instability" in unstable["message"] and not unstable["within"]
    assert unstable["verdict"] == "unstable"
    verdicts = {(s, v): w for s, v, w in zip(table["series"], table["value"],
                                             table["verdict"]) if isinstance(w, str)}
    assert verdicts == {
        ("reference", ""): "within", ("dt-heun", "0.025"): "within",
        ("dt-heun", "0.05"): "within", ("dt-heun", "0.1"): "within",
        ("dt-heun", "0.2"): "outside", ("dt-verlet", "0.025"): "within",
        ("dt-verlet", "0.05"): "within", ("dt-verlet", "0.1"): "within",
        ("dt-verlet", "0.2"): "unstable", ("tolerance", "0.0001"): "outside",
        ("tolerance", "1e-06"): "unresolved", ("tolerance", "1e-08"): "within",
        ("tolerance", "1e-10"): "within", ("N", "128"): "outside", ("N", "256"): "within",
        ("N", "512"): "within"}
    cheap = table[(table["series"] == "dt-verlet") & (table["value"] == "0.1")].iloc[0]
    heun = table[(table["series"] == "dt-heun") & (table["value"] == "0.1")].iloc[0]
    assert cheap["cpu_per_strain"] == pytest.approx(0.6 * heun["cpu_per_strain"])
    assert heun["cpu_per_strain"] == pytest.approx(1e-3 / (1e-2 * 0.1))
    assert heun["production_cpu_time"] == pytest.approx(heun["cpu_per_strain"] * 8)
    assert heun["power_residual"] == pytest.approx(0.1 * 0.1 ** 2 / 2.0)
    assert heun["power_residual_err"] == pytest.approx(1e-4 / math.sqrt(4) / 2.0)  # 4 replicas


def test_recommendation_is_the_cheapest_within(study):
    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=1.0)
    r = cost.recommend(table, {"dt": 0.1, "integrator": "heun",
                               "contact_tolerance": 1e-10})
    # heun: dt 0.1 has 0.4 sigma, 0.2 has 1.6; verlet 0.1: 0.2 sigma, cheaper;
    # tolerance 1e-6 is unresolved (0.8 sigma, +- 0.5): not taken
    assert r["dt"] == {"heun": 0.1, "verlet": 0.1}
    assert r["integrator"] == "verlet" and r["dt_choice"] == 0.1
    assert r["contact_tolerance"] == 1e-8
    assert r["current_dt_verdict"] == "within"
    assert r["current_tolerance_verdict"] == "within"
    r = cost.recommend(table, {"dt": 0.2, "integrator": "heun",
                               "contact_tolerance": 1e-6})
    assert r["current_dt_verdict"] == "outside"
    assert r["current_tolerance_verdict"] == "unresolved"
    assert any("verlet: unstable from dt = 0.2" in n for n in r["notes"])
    text = cost.summary_markdown(table, r)
    assert "integrator verlet, dt = 0.1" in text and "unstable" in text


def test_recommendation_stops_at_the_first_failure(study):
    """A dt that fails stops the series even if a larger one happens to pass."""
    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=1.0)
    table.loc[(table["series"] == "dt-heun") & (table["value"] == "0.05"), "within"] = False
    assert cost.recommend(table)["dt"]["heun"] == 0.025


def test_a_tighter_standard_moves_the_choice(study):
    """With a standard run twice as long (errors sqrt(2) smaller) heun dt =
    0.1 (0.57 +- 0.71 sigma_std now) is no longer confidently within."""
    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=2.0)
    row = table[(table["series"] == "dt-heun") & (table["value"] == "0.1")].iloc[0]
    assert row["verdict"] == "unresolved"
    assert cost.recommend(table)["dt"]["heun"] == 0.05


def test_record_unstable_needs_an_instability(tmp_path):
    log = tmp_path / "run.log"
    log.write_text("error: internal: ValueError: something else\n")
    with pytest.raises(cost.CostError, match="does not report"):
        cost.record_unstable(log, tmp_path / "out.nc")
    assert not (tmp_path / "out.nc").exists()


def test_missing_run_file_is_named(study, tmp_path):
    plan, ref = study
    plan = plan + [{"series": "N", "value": "1024", "path": str(tmp_path / "gone.nc")}]
    with pytest.raises(cost.CostError, match="gone.nc"):
        cost.cost_table(plan, ref, 1.0)


# ---------------------------------------------------------------- figure, CLIs

CURRENT = {"dt": 0.1, "integrator": "heun", "contact_tolerance": 1e-10}


def test_default_rows_are_the_current_settings(study):
    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=1.0, current=CURRENT)
    marked = table[table["default"]]
    assert sorted(zip(marked["series"], marked["value"])) == [
        ("dt-heun", "0.1"), ("tolerance", "1e-10")]
    assert not cost.cost_table(plan, ref, 1.0)["default"].any()
    with pytest.raises(cost.CostError, match="contact_tolerance"):
        cost.cost_table(plan, ref, 1.0, current={"dt": 0.1, "integrator": "heun"})


def _drawn_tick_labels(ax):
    """The tick labels a panel shows (matplotlib keeps labels of ticks outside
    the view too)."""
    shown = []
    for axis, k, (lo, hi) in ((ax.xaxis, 0, ax.get_xlim()), (ax.yaxis, 1, ax.get_ylim())):
        for label in axis.get_ticklabels(which="both"):
            at = label.get_position()[k]
            if label.get_visible() and label.get_text() and \
                    min(lo, hi) * (1 - 1e-9) <= at <= max(lo, hi) * (1 + 1e-9):
                shown.append(label)
    return shown


def _assert_texts_apart(fig):
    """No two texts of the drawn figure overlap (renderer boxes): the point
    labels and every other text of the panels, the titles and the legend."""
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    boxes = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        boxes += [t.get_window_extent(renderer) for t in ax.texts if t.get_text()]
        boxes += [t.get_window_extent(renderer) for t in _drawn_tick_labels(ax)]
        boxes += [axis.label.get_window_extent(renderer) for axis in (ax.xaxis, ax.yaxis)]
        boxes.append(ax.title.get_window_extent(renderer))
        boxes.append(ax._right_title.get_window_extent(renderer))
    if fig._suptitle is not None:
        boxes.append(fig._suptitle.get_window_extent(renderer))
    boxes += [t.get_window_extent(renderer) for t in fig.legends[0].get_texts()]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not a.overlaps(b), f"two texts overlap: {a} and {b}"


def test_figure_front_default_and_labels_clear_of_each_other(study):
    from figures import cost as figure

    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=1.0, current=CURRENT)
    fig = figure.draw(table)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == len(OBS)
    for ax in axes:
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
        gids = {line.get_gid() for line in ax.lines}
        assert {"front", "default"} <= gids
        (default,) = [line for line in ax.lines if line.get_gid() == "default"]
        heun = table[(table["series"] == "dt-heun") & (table["value"] == "0.1")].iloc[0]
        assert heun["production_cpu_time"] in default.get_xdata()
        assert [line for line in ax.lines if len(line.get_ydata()) == 2
                and np.allclose(line.get_ydata(), 1.0)], "the line at sigma_std"
        labels = [t for t in ax.texts if t.get_gid() == "label"]
        assert labels, "the front and the defaults are labelled"
        assert len(labels) < len(table) // 2, "only the front and the defaults"
    _assert_texts_apart(fig)
    # the front of p (every observable shifts alike): verlet 0.1 is the
    # cheapest with its error, heun 0.2 cheaper still, none beats both
    p = axes[0]
    (line,) = [line for line in p.lines if line.get_gid() == "front"]
    xs, ys = line.get_xdata(), line.get_ydata()
    assert np.all(np.diff(xs) >= 0) and np.all(np.diff(ys) <= 0), "a staircase"
    verlet = table[(table["series"] == "dt-verlet") & (table["value"] == "0.1")].iloc[0]
    assert verlet["production_cpu_time"] in xs
    assert "dt-verlet 0.2" in fig._suptitle.get_text()
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    for text in ("strain (statistical)", "solver tolerance", figure.FRONT_LABEL,
                 figure.DEFAULT_LABEL, figure.WITHIN_LABEL, figure.UNRESOLVED_LABEL):
        assert text in texts
    # tolerance 1e-6 is unresolved: an open marker; 1e-4 (outside) a filled one
    tolerance = table[table["series"] == "tolerance"]
    x_of = dict(zip(tolerance["value"], tolerance["production_cpu_time"]))
    styles = [(line.get_markerfacecolor(), list(line.get_xdata())) for line in p.lines
              if line.get_marker() == "^"]
    assert any(face == "white" and x_of["1e-06"] in xs for face, xs in styles)
    assert any(face != "white" and x_of["0.0001"] in xs for face, xs in styles)


def test_labels_of_crowded_points_stay_apart(study):
    """Eleven labelled points (all defaults) within a few per cent of each
    other: every label placed covers no other text."""
    from figures import cost as figure

    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=1.0, current=CURRENT)
    crowd = table["series"].isin(["dt-heun", "dt-verlet", "tolerance"]) \
        & (table["status"] == "ok")
    k = np.arange(crowd.sum())
    table.loc[crowd, "production_cpu_time"] = 10.0 * 1.03 ** k
    for name in OBS:
        table.loc[crowd, f"{name}_ratio"] = 0.5 * 1.05 ** k
    table.loc[crowd, "default"] = True
    fig = figure.draw(table)
    for ax in fig.axes:
        assert [t for t in ax.texts if t.get_gid() == "label"]
    _assert_texts_apart(fig)


def test_front_is_the_points_no_other_beats():
    from figures.cost import front

    x = np.array([1.0, 2.0, 3.0, 3.0, 4.0, 5.0])
    y = np.array([5.0, 6.0, 2.0, 1.0, 1.0, 0.5])
    assert front(x, y) == [0, 3, 5]


def test_command_lines_table_and_figure(study, tmp_path):
    plan, ref = study
    csv, md = tmp_path / "cost.csv", tmp_path / "summary.md"
    out = subprocess.run(
        [sys.executable, "-m", "analysis", "cost-table", "--plan", json.dumps(plan),
         "--reference", *ref, "--standard-strain", "1", "--current",
         json.dumps({"dt": 0.1, "integrator": "heun", "contact_tolerance": 1e-10}),
         "--csv", str(csv), "--summary", str(md)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(csv)
    assert len(table) == len(plan) + 2
    assert table["default"].sum() == 2  # heun dt 0.1 and tolerance 1e-10
    assert "Cheapest within" in md.read_text()
    pdf, png = tmp_path / "cost.pdf", tmp_path / "cost.png"
    out = subprocess.run([sys.executable, "-m", "figures", "cost", "--table", str(csv),
                          "--pdf", str(pdf), "--png", str(png)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert pdf.stat().st_size > 1000 and png.stat().st_size > 1000
    bad = subprocess.run([sys.executable, "-m", "analysis", "cost-table", "--plan", "[]",
                          "--reference", str(tmp_path / "none.nc"), "--standard-strain",
                          "1", "--csv", str(csv)], capture_output=True, text=True)
    assert bad.returncode == 2 and "none.nc" in bad.stderr


# ---------------------------------------------------------------- the engine

def test_engine_records_cpu_time_and_exits_3_when_unstable(tmp_path):
    from engine.cli import main

    out = tmp_path / "run.nc"
    status = main(["run", "--quiet", "--N", "64", "--alpha", "1.02", "--phi", "0.64",
                   "--gammadot", "0.05", "--warmup-strain", "0.01", "--strain", "0.02",
                   "--sample-interval", "0.005", "--out", str(out)])
    assert status == 0
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert 0 < ds.attrs["stepping_cpu_time"] <= ds.attrs["cpu_time"]
    record = cost.read_cost_run(out)
    assert record["cpu_per_strain"] > 0 and record["status"] == "ok"
    status = main(["run", "--quiet", "--N", "64", "--alpha", "1.0", "--phi", "0.62",
                   "--gammadot", "0.01", "--dt", "8", "--k-d", "0", "--warmup-strain",
                   "0", "--strain", "400", "--sample-interval", "1",
                   "--out", str(tmp_path / "unstable.nc")])
    assert status == 3


def test_tolerances_are_told_apart_however_small(study):
    """1e-10 is not 'the same' as the reference's 1e-12 (no absolute
    tolerance in the comparison): a failing 1e-10 stops the series there."""
    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=1.0)
    table.loc[(table["series"] == "tolerance") & (table["value"] == "1e-10"),
              "within"] = False
    assert cost.recommend(table)["contact_tolerance"] == 1e-12


def test_noise_is_taken_out_of_the_systematic_error(tmp_path):
    """A deviation of 1.4 sigma_std whose own noise is sqrt(4/3) sigma_std is
    an estimated systematic error of sqrt(1.96 - 4/3) = 0.79 sigma_std, but
    its interval 1.4 +- 2.3 straddles sigma_std: unresolved (one run per
    setting: the path without replicas)."""
    ref = write_run(tmp_path / "ref.nc", strain=1.5)
    # dev_err = sqrt(2) * SIGMA1 / sqrt(1.5) = sqrt(4/3) sigma_std (standard strain 1)
    path = write_run(tmp_path / "dt.nc", shift=0.02 * 1.4, strain=1.5, dt=0.1)
    plan = [{"series": "dt-heun", "value": "0.1", "path": path, "settings": {}}]
    table = cost.cost_table(plan, ref, standard_strain=1.0)
    row = table[table["series"] == "dt-heun"].iloc[0]
    for name in OBS:
        assert row[f"{name}_ratio"] == pytest.approx(1.4)
        assert row[f"{name}_sys_ratio"] == pytest.approx(math.sqrt(1.96 - 4 / 3))
    assert row["verdict"] == "unresolved" and not row["within"]
    assert row["replicas"] == 1 and np.isnan(row["p_spread_err"])


def test_replicas_are_combined_as_independent(tmp_path):
    """Mean of the replicas, its error sqrt(sum err^2) / K from the runs' own
    errors, one run's error their rms, and the spread's error of the mean
    std(x) / sqrt(K) as a check."""
    paths = [write_run(tmp_path / "a.nc", jitter=1.0, strain=4.0),
             write_run(tmp_path / "b.nc", jitter=-1.0, strain=1.0),
             write_run(tmp_path / "c.nc", jitter=0.0, strain=1.0)]
    records = [cost.read_cost_run(p) for p in paths]
    combined = cost.combine_replicas(records)
    assert combined["replicas"] == 3
    for name in OBS:
        x = [r[name] for r in records]
        err = np.array([SIGMA1[name] / 2, SIGMA1[name], SIGMA1[name]])
        assert combined[name] == pytest.approx(np.mean(x))
        assert combined[f"{name}_err"] == pytest.approx(math.sqrt(np.sum(err ** 2)) / 3)
        assert combined[f"{name}_run_err"] == pytest.approx(math.sqrt(np.mean(err ** 2)))
        assert combined[f"{name}_spread_err"] == pytest.approx(
            np.std(x, ddof=1) / math.sqrt(3))
    assert combined["cpu_per_strain"] == pytest.approx(
        np.mean([r["cpu_per_strain"] for r in records]))
    log = tmp_path / "u.log"
    log.write_text("error: numerical instability: too fast\n")
    cost.record_unstable(log, tmp_path / "u.nc")
    unstable = cost.combine_replicas(records + [cost.read_cost_run(tmp_path / "u.nc")])
    assert unstable["status"] == "unstable" and unstable["replicas"] == 4


def test_replicas_set_the_standard_error_and_the_spread_check(study):
    """sigma_std from one run's error (not the replica mean's); the summary
    reports the spread check: the JITTER offsets have std 0.456 run errors,
    so the spread's error of the mean is 0.456 / 2 run errors against the
    runs' own 1 / 2: ratio 0.456."""
    plan, ref = study
    table = cost.cost_table(plan, ref, standard_strain=1.0)
    reference = table[table["series"] == "reference"].iloc[0]
    assert reference["replicas"] == 4
    for name in OBS:
        assert reference[f"{name}_run_err"] == pytest.approx(SIGMA1[name] / math.sqrt(8))
        assert reference[f"{name}_err"] == pytest.approx(SIGMA1[name] / math.sqrt(32))
    text = cost.summary_markdown(table, cost.recommend(table))
    ratio = float(np.std(JITTER, ddof=1))
    assert f"p {ratio:.2f}" in text
    assert "1e-06 | 4 |" in text and "| unresolved |" in text


@pytest.mark.parametrize("dev, dev_err, expected", [
    (0.2, 0.25, "within"),      # 0.2 + 0.5 <= 1
    (0.5, 0.25, "within"),      # on the line: 1.0 <= 1
    (-0.3, 0.25, "within"),     # the sign does not matter
    (1.6, 0.25, "outside"),     # 1.6 - 0.5 > 1
    (-1.6, 0.25, "outside"),
    (0.9, 0.25, "unresolved"),  # 0.4 .. 1.4 straddles 1
    (1.4, 0.25, "unresolved"),  # 0.9 .. 1.9
    (0.0, 0.6, "unresolved"),   # too noisy to say, even at no deviation
    (math.nan, 0.1, "unresolved"),
])
def test_verdict_rule(dev, dev_err, expected):
    assert cost.verdict(dev, dev_err, 1.0) == expected


def test_standard_error_is_the_median_over_settings_at_the_reference_N(tmp_path):
    """sigma_std from every run of the longest strain at the reference's N
    (median of their errors): a reference with twice the error of three time
    steps does not set it, nor does another N with five times, nor a shorter
    strain run."""
    ref = [write_run(tmp_path / f"ref{k}.nc", err_scale=2.0) for k in range(2)]
    plan = [{"series": "dt-heun", "value": f"{dt:g}", "settings": {},
             "paths": [write_run(tmp_path / f"dt{dt}.nc", dt=dt)]} for dt in (0.05, 0.1, 0.2)]
    plan.append({"series": "N", "value": "512", "settings": {},
                 "paths": [write_run(tmp_path / "N512.nc", N=512, err_scale=5.0)]})
    plan.append({"series": "strain", "value": "1", "settings": {},
                 "paths": [write_run(tmp_path / "s1.nc", strain=1.0, err_scale=3.0)]})
    table = cost.cost_table(plan, ref, standard_strain=1.0)
    standard = table[table["kind"] == "threshold"].iloc[0]
    for name in OBS:  # median of (2, 1, 1, 1) run errors of strain 8, times sqrt(8)
        assert standard[f"{name}_error"] == pytest.approx(SIGMA1[name])


def test_rounds_whose_team_waited_are_reported(tmp_path, capsys):
    """``team_wait_share`` of the several-thread lines: a round whose most
    idle thread waited more than ``TEAM_WAIT_REPORTED`` is counted in the
    printout; lines without it (one thread, or an older bench) count as
    unknown."""
    from analysis.__main__ import main

    lines = [json.dumps({"alpha": 2.0, "integrator": "heun", "N": 1024, "threads": t,
                         "particle_steps_per_second": v, **extra})
             for t, v, extra in ((1, 2e6, {}), (2, 3.5e6, {"team_wait_share": [0.02, 0.01]}),
                                 (1, 2e6, {}), (2, 2.6e6, {"team_wait_share": [0.25, 0.0]}),
                                 (1, 2e6, {}), (2, 3.4e6, {}))]
    assert cost.thread_round_waits(lines) == {(2.0, "heun", 1024, 2): [0.02, 0.25, None]}
    bench = tmp_path / "threads.jsonl"
    bench.write_text("\n".join(lines) + "\n")
    out = tmp_path / "speed.yaml"
    out.write_text("speeds: [{alpha: 2.0, integrator: heun, N: 1024, "
                   "particle_steps_per_second: 1.0e6}]\n")
    main(["thread-speedup", str(bench), "--command", "c", "--machine", "m",
          "--speed-file", str(out)])
    assert "in 1 of 2 rounds a thread waited more than 10% of its time at barriers " \
           "(up to 25%)" in capsys.readouterr().out
