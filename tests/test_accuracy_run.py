"""Tests of the accuracy rules in the run driver (``engine.run.AccuracyRule``;
docs/stopping.md): a warm-up that ends at the detected steady state and a
production that ends when target errors are reached, from the command line
and from ``engine.run.execute``; the decisions against the pure rules of
``timeseries``; stop and resume bit for bit; fixed strains unchanged."""
import numpy as np
import pytest

from engine import Scene, measure, output, run
from engine import checkpoint as ckpt
from engine.cli import main, parse_target
from engine.prepare import initial_state
from timeseries import stopping
from timeseries.stopping import Target

#: A tiny spheroid scene at a high shear rate (200 steps per unit strain):
#: its rotation rate wz decorrelates within a few samples of 0.1 strain.
SCENE = Scene(N=64, alpha=1.5, phi=0.62, gammadot=0.05, dt=0.1, seed=2)
#: Sampled every 20 steps, checked every 10 samples; at most 20 strain of
#: warm-up and 40 of production.
AUTO = run.RunSpec(warmup_strain=20.0, strain=40.0, sample_interval=0.1, warmup="auto",
                   warmup_observables=("wz",),
                   targets=(Target("wz_over_gammadot", error=0.01),),
                   check_interval=1.0)
CLI_SCENE = ["--N", "64", "--alpha", "1.5", "--phi", "0.62", "--gammadot", "0.05",
             "--dt", "0.1", "--seed", "2"]


def _start():
    return initial_state(SCENE, relax_overlaps=False)


@pytest.fixture(scope="module")
def auto_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("auto") / "run.nc"
    return run.execute(SCENE, AUTO, out, run.RunOptions(initial_state=_start()))


def test_auto_run_stops_when_targets_are_reached(auto_run):
    a = auto_run.attrs
    per_step = SCENE.gammadot * SCENE.dt
    assert auto_run.status == "complete"
    assert a["warmup_rule"] == "mser" and a["production_rule"] == "targets"
    assert a["warmup_reason"] == "steady" and a["stop_reason"] == "targets reached"
    assert a["wz_over_gammadot_target_met"] == 1
    assert a["wz_over_gammadot_error_achieved"] <= a["wz_over_gammadot_target_error"] \
        == 0.01
    # before the maximum production, after the shortest MSER can judge
    assert 0 < a["stop_strain"] < AUTO.max_strain
    assert a["steps"] < run.Schedule.of(SCENE, AUTO).total_steps
    assert a["steps"] == a["warmup_steps"] + a["production_steps"]
    assert a["production_steps"] == a["samples"] * a["sample_steps"]
    assert a["samples"] == len(auto_run.strain) > 0
    assert a["stop_strain"] == pytest.approx(a["production_steps"] * per_step) \
        == pytest.approx(a["production_strain"])
    assert a["warmup_strain"] == pytest.approx(a["warmup_steps"] * per_step)
    assert a["warmup_discarded_strain"] == pytest.approx(a["warmup_steps"] * per_step)
    assert a["warmup_discarded_samples"] * a["sample_steps"] == a["warmup_steps"]
    assert a["warmup_cut_wz"] == a["warmup_discarded_samples"]
    assert abs(a["warmup_drift_z_wz"]) <= 2.0
    # the production series starts at the cut, and only it is summarised
    assert auto_run.strain[0] == pytest.approx(a["production_start_strain"] + 0.1)
    again = measure.summarise(auto_run.series, SCENE, AUTO.measure)
    assert again == auto_run.summary
    ds = output.read_run(auto_run.out)
    assert ds.sizes["strain"] == a["samples"]
    for name in ("warmup_reason", "warmup_discarded_strain", "stop_reason", "targets",
                 "wz_over_gammadot_error_achieved", "check_samples"):
        assert ds.attrs[name] == a[name], name


def test_the_stop_is_the_first_check_that_meets_the_targets(auto_run):
    """The pure rule of timeseries.stopping, applied to the production series
    of the output, stops at its end and not at the check before."""
    rule = stopping.StoppingRule(AUTO.targets, AUTO.min_strain, AUTO.max_strain)
    per_sample = 0.1 * 1.0  # the grid strain is whole steps times gammadot dt
    check = auto_run.attrs["check_samples"]
    first = auto_run.attrs["warmup_discarded_samples"]
    count = first + len(auto_run.strain)
    assert count % check == 0

    def decision(produced):
        series = {name: values[:produced] for name, values in auto_run.series.items()}
        estimates = measure.summarise(series, SCENE, AUTO.measure)
        return rule.decide(produced * per_sample, produced, estimates)

    assert decision(len(auto_run.strain)).reason == stopping.TARGETS_REACHED
    assert not decision(len(auto_run.strain) - check).stop


def test_auto_warmup_cuts_the_series_of_the_same_trajectory(auto_run, tmp_path):
    """Sampled from step 0 like a run without warm-up, an automatic warm-up
    follows the same trajectory: its production series is that run's series
    from the cut on."""
    a = auto_run.attrs
    plain = run.RunSpec(warmup_strain=0.0, strain=(a["steps"] // 20) * 0.1,
                        sample_interval=0.1)
    whole = run.execute(SCENE, plain, tmp_path / "plain.nc",
                        run.RunOptions(initial_state=_start()))
    assert whole.attrs["steps"] == a["steps"]
    cut = a["warmup_discarded_samples"]
    for name, values in auto_run.series.items():
        np.testing.assert_array_equal(values, whole.series[name][cut:], err_msg=name)
    np.testing.assert_array_equal(auto_run.system.pos, whole.system.pos)


def assert_same_run(reference, other):
    """Two run files of the same run: every variable bit for bit, and the
    rules' decisions and the phases as run."""
    a, b = output.read_run(reference), output.read_run(other)
    assert set(a.variables) == set(b.variables)
    for name in a.variables:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    for name in a.attrs:
        if name.startswith(("warmup_", "stop_", "wz_over")) or name in (
                "steps", "samples", "production_start_strain", "end_strain"):
            assert a.attrs[name] == b.attrs[name], name


def test_stopped_and_resumed_run_ends_as_the_uninterrupted_one(auto_run, tmp_path):
    start = _start()
    out = tmp_path / "split.nc"
    # in the warm-up before any check, between checks (mid-interval), and
    # late in the production (the rule's state comes from the checkpoint)
    for stop in (55, 1010, auto_run.attrs["steps"] - 30):
        part = run.execute(SCENE, AUTO, out,
                           run.RunOptions(initial_state=start, stop_after_steps=stop))
        assert part.status == "stopped", stop
    last = run.execute(SCENE, AUTO, out, run.RunOptions(initial_state=start))
    assert last.status == "complete"
    assert output.read_run(out).attrs["resumes"] == 3
    assert_same_run(auto_run.out, out)


def test_segments_carry_the_rules_and_pass_a_finished_run_on(auto_run, tmp_path):
    """Segments of an accuracy-decided run cut its longest schedule into
    fractions (``--stop-at-fraction k/K``); the segment in which the rules
    end the run writes the finished state, the segments after it and the
    last job pass it on, and the run file is the uninterrupted run's."""
    total = run.Schedule.of(SCENE, AUTO).total_steps
    segments = 6
    ends = [total * k // segments for k in range(1, segments)]
    steps = auto_run.attrs["steps"]
    # the run ends in the second segment or later, before the last one
    assert ends[0] < steps < ends[-1], (ends, steps)
    start = _start()
    previous = None
    for k, end in enumerate(ends, start=1):
        out = tmp_path / f"run.segment~{k}-of-{segments}.npz"
        part = run.execute(SCENE, AUTO, out, run.RunOptions(
            initial_state=start, resume_from=previous, segment_end=end))
        assert part.status == "segment" and out.exists(), k
        assert not run.default_checkpoint_path(out).exists()
        step = ckpt.load(out)[2]["run_step"]
        assert step == min(end, steps), (k, step)
        if end >= steps:
            assert "accuracy rules ended it" in part.reason
        previous = out
    final = run.execute(SCENE, AUTO, tmp_path / "run.nc",
                        run.RunOptions(initial_state=start, resume_from=previous))
    assert final.status == "complete"
    assert output.read_run(final.out).attrs["resumes"] == segments - 1
    assert_same_run(auto_run.out, final.out)


def test_run_stops_at_max_strain_when_targets_are_out_of_reach(tmp_path, capsys):
    out = tmp_path / "max.nc"
    status = main(["run"] + CLI_SCENE + [
        "--sample-interval", "0.1", "--warmup", "auto", "--warmup-max-strain", "1",
        "--warmup-observables", "wz", "--target", "wz_over_gammadot=1e-5",
        "--target", "p=0.001%", "--max-strain", "2", "--out", str(out),
        "--progress", "lines"])
    err = capsys.readouterr().err
    assert status == 0, err
    ds = output.read_run(out)
    a = ds.attrs
    # 10 samples are too few for MSER: the warm-up ends at its maximum
    assert a["warmup_reason"] == "max strain" and a["warmup_discarded_samples"] == 10
    assert a["warmup_discarded_strain"] == pytest.approx(1.0)
    assert a["stop_reason"] == "max strain" and a["stop_strain"] == pytest.approx(2.0)
    assert a["samples"] == 20 and a["steps"] == 600
    assert a["wz_over_gammadot_target_met"] == 0 and a["p_target_met"] == 0
    assert a["p_target_error"] == pytest.approx(1e-5 * abs(float(ds["p"])))
    assert a["targets"] == "wz_over_gammadot=1e-05,p=0.001%"
    assert "warm-up: max strain" in err and "production: max strain" in err


def test_fixed_strains_keep_their_identity_and_schedule():
    """Without the accuracy options a run is what it always was: the same
    identity (checkpoints stay valid), the same schedule, ``FixedStrain``."""
    spec = run.RunSpec(warmup_strain=0.5, strain=2.0, sample_interval=0.1)
    assert spec.fixed_strains
    assert spec.identity() == {"warmup_strain": 0.5, "strain": 2.0,
                               "sample_interval": 0.1, "measure": list(measure.GROUPS)}
    schedule = run.Schedule.of(SCENE, spec)
    assert (schedule.warmup_steps, schedule.sample_steps, schedule.samples,
            schedule.sample_from) == (100, 20, 20, 100)
    targeted = run.RunSpec(warmup_strain=0.5, strain=2.0, sample_interval=0.1,
                           targets=(Target("p", relative=0.5),))
    assert not targeted.fixed_strains and "targets" in targeted.identity()
    assert run.Schedule.of(SCENE, targeted).sample_from == 100


def test_fixed_warmup_with_targets_samples_the_fixed_grid(tmp_path):
    """A fixed warm-up with targets samples where the fixed run does; a loose
    target stops it early, on a prefix of the fixed run's series."""
    fixed = run.RunSpec(warmup_strain=0.5, strain=25.0, sample_interval=0.1)
    loose = run.RunSpec(warmup_strain=0.5, strain=25.0, sample_interval=0.1,
                        targets=(Target("wz_over_gammadot", error=0.05),),
                        check_interval=0.5)
    start = _start()
    a = run.execute(SCENE, fixed, tmp_path / "fixed.nc",
                    run.RunOptions(initial_state=start))
    b = run.execute(SCENE, loose, tmp_path / "loose.nc",
                    run.RunOptions(initial_state=start))
    assert b.attrs["stop_reason"] == "targets reached" and b.attrs["warmup_reason"] \
        == "fixed strain"
    n = len(b.strain)
    assert 0 < n < len(a.strain) and n % 5 == 0
    np.testing.assert_array_equal(a.strain[:n], b.strain)
    for name in b.series:
        np.testing.assert_array_equal(a.series[name][:n], b.series[name], err_msg=name)


@pytest.mark.parametrize("args, message", [
    (["--min-strain", "1"], "--min-strain needs --target"),
    (["--max-strain", "1"], "--max-strain needs --target"),
    (["--warmup-max-strain", "1"], "--warmup-max-strain needs --warmup auto"),
    (["--warmup-observables", "p"], "--warmup-observables needs --warmup auto"),
    (["--check-every", "1"], "--check-every needs --warmup auto or --target"),
    (["--target", "p"], "expected NAME=ERROR or NAME=PERCENT%"),
    (["--target", "p=abc"], "expected NAME=ERROR or NAME=PERCENT%"),
    (["--target", "p=-1%"], "must be a positive number"),
    (["--target", "bogus=0.1"], "target 'bogus' is not a summary value"),
    (["--target", "p=0.1", "--target", "p=1%"], "more than one target"),
    (["--target", "p=0.1", "--measure", "velocity"], "target 'p' is not a summary"),
    (["--target", "p=0.1", "--min-strain", "3", "--max-strain", "2"], "min_strain"),
    (["--warmup", "auto", "--warmup-observables", "pressure_tensor"],
     "'pressure_tensor' is not a scalar series"),
    (["--warmup", "auto", "--warmup-min-strain", "5", "--warmup-max-strain", "1"],
     "warmup_min_strain = 5"),
    (["--warmup", "sometimes"], "invalid choice"),
    (["--warmup", "auto", "--check-every", "0"], "check_interval = 0"),
])
def test_bad_accuracy_options_give_one_line_errors(args, message, capsys, tmp_path):
    try:
        status = main(["run"] + CLI_SCENE + ["--out", str(tmp_path / "run.nc")] + args)
    except SystemExit as exit_:
        status = exit_.code
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert message in err, err


def test_target_texts():
    assert parse_target("wz_over_gammadot=0.005") == Target("wz_over_gammadot",
                                                            error=0.005)
    assert parse_target(" p = 2% ") == Target("p", relative=0.02)
    spec = run.RunSpec(targets=(parse_target("p=2%"), parse_target("z=0.01")))
    assert spec.targets_text() == "p=2%,z=0.01"


def test_command_line_run_with_wall_time_stops_ends_as_the_uninterrupted_one(
        auto_run, tmp_path, capsys):
    """The same run from the command line, stopped by --max-wall-time (exit
    75) and run again until complete: the run file is the uninterrupted
    run's, whatever the sessions' lengths."""
    from engine.run import EXIT_RESUME

    out = tmp_path / "cli.nc"
    args = ["run"] + CLI_SCENE + [
        "--warmup-strain", "20", "--strain", "40", "--sample-interval", "0.1",
        "--warmup", "auto", "--warmup-observables", "wz",
        "--target", "wz_over_gammadot=0.01", "--check-every", "1", "--quiet",
        "--max-wall-time", "0.25", "--out", str(out)]
    # the command line starts from a relaxed random state; the fixture does
    # not, so compare with the same command run in one session
    whole = tmp_path / "whole.nc"
    assert main(args[:-4] + ["--out", str(whole)]) == 0
    statuses = []
    while len(statuses) < 40:
        statuses.append(main(args))
        if statuses[-1] != EXIT_RESUME:
            break
    capsys.readouterr()
    assert statuses[-1] == 0 and len(statuses) > 1, statuses
    a, b = output.read_run(whole), output.read_run(out)
    assert a.attrs["stop_reason"] == b.attrs["stop_reason"]
    assert b.attrs["resumes"] == len(statuses) - 1
    for name in a.variables:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
