"""Tests of ``python -m engine run``: help, one-line errors for bad input,
progress, --max-wall-time and resume, SIGKILL and resume (subprocess)."""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from engine import checkpoint as ckpt
from engine import output
from engine.cli import main
from engine.run import EXIT_RESUME

ROOT = Path(__file__).resolve().parent.parent
#: A tiny sphere scene at a high shear rate: 1000 steps per unit strain.
SCENE_ARGS = ["--N", "64", "--alpha", "1", "--phi", "0.62", "--gammadot", "1e-2",
              "--dt", "0.1", "--seed", "4"]
SHORT_ARGS = ["--warmup-strain", "0.1", "--strain", "0.2", "--sample-interval", "0.02"]


def run_main(args, capsys):
    try:
        status = main(["run"] + args)
    except SystemExit as exit_:
        status = exit_.code
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_help_gives_units_and_defaults(capsys):
    status, out, _ = run_main(["--help"], capsys)
    assert status == 0
    for text in ("--gammadot", "1/t0", "(default: 0.0001)", "--max-wall-time",
                 f"{EXIT_RESUME}", "--init-from", "--restart", "--quiet", "d_s",
                 "--checkpoint-every", "--measure"):
        assert text in out, text


@pytest.mark.parametrize("args, message", [
    (["--N", "abc"], "--N: not an integer"),
    (["--N", "63"], "N = 63"),
    (["--phi", "1.5"], "phi = 1.5"),
    (["--phi", "nan"], "NaN"),
    (["--gammadot", "0"], "gammadot > 0"),
    (["--mu", "-1"], "mu = -1"),
    (["--integrator", "rk4"], "invalid choice"),
    (["--strain", "0"], "strain = 0"),
    (["--strain", "1", "--sample-interval", "2"], "sample_interval = 2"),
    (["--measure", "stress,bogus"], "unknown measurement group 'bogus'"),
    (["--warmup-strain", "-1"], "warmup_strain = -1"),
    (["--max-wall-time", "-5"], "max_wall_time"),
    (["--threads", "0"], "positive integer"),
    (["--threads", "100000"], "threads = 100000"),
    (["--bogus-option", "1"], "unrecognized arguments"),
    (["--out", "/nonexistent/folder/run.nc"], "does not exist"),
    (["--init-from", "/nonexistent.nc"], "no such file"),
])
def test_bad_input_gives_one_line_error(args, message, capsys, tmp_path):
    if "--out" not in args:
        args = args + ["--out", str(tmp_path / "run.nc")]
    status, _, err = run_main(SCENE_ARGS + SHORT_ARGS + args, capsys)
    assert status == 2
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("error: ") and message in err, err
    assert "Traceback" not in err


def test_missing_out_and_unreadable_files(capsys, tmp_path):
    status, _, err = run_main(SCENE_ARGS, capsys)
    assert status == 2 and err.count("\n") == 1 and "--out" in err
    garbage = tmp_path / "garbage.nc"
    garbage.write_bytes(b"\x89HDF garbage")
    status, _, err = run_main(SCENE_ARGS + SHORT_ARGS + [
        "--init-from", str(garbage), "--out", str(tmp_path / "a.nc")], capsys)
    assert status == 2 and err.count("\n") == 1 and "cannot read" in err, err
    out = tmp_path / "b.nc"
    checkpoint = Path(str(out) + ".checkpoint.npz")
    checkpoint.write_bytes(b"PK\x03\x04 truncated")
    status, _, err = run_main(SCENE_ARGS + SHORT_ARGS + ["--out", str(out)], capsys)
    assert status == 2 and err.count("\n") == 1, err
    assert "unreadable" in err and "--restart" in err and str(checkpoint) in err


def test_max_wall_time_stops_with_resume_code_then_resume_completes(capsys, tmp_path):
    out = tmp_path / "run.nc"
    args = SCENE_ARGS + SHORT_ARGS + ["--out", str(out)]
    # a limit shorter than the preparation: stops before the first step
    status, _, err = run_main(args + ["--max-wall-time", "0.001"], capsys)
    assert status == EXIT_RESUME, err
    assert "stopped (max_wall_time = 0.001 s)" in err
    assert not out.exists() and Path(str(out) + ".checkpoint.npz").exists()
    assert "run again to resume" in err
    status, _, err = run_main(args, capsys)
    assert status == 0, err
    assert "resuming from" in err and "production" in err and "particle-steps/s" in err
    ds = output.read_run(out)
    assert ds.attrs["resumed"] == 1 and ds.sizes["strain"] == 10
    assert not Path(str(out) + ".checkpoint.npz").exists()
    # complete: running it again is refused, --restart redoes it quietly
    status, _, err = run_main(args, capsys)
    assert status == 2 and "already exists" in err
    status, _, err = run_main(args + ["--restart", "--quiet"], capsys)
    assert status == 0 and err == ""
    again = output.read_run(out)
    assert again.attrs["resumed"] == 0
    for name in ds.data_vars:
        np.testing.assert_array_equal(ds[name].values, again[name].values)


@pytest.mark.slow  # fresh engine processes
def test_sigkill_then_resume_loses_at_most_one_interval(tmp_path):
    """Kill a run with SIGKILL after its first checkpoint, at an arbitrary
    moment; running the same command again resumes from the checkpoint and
    ends bit for bit where an uninterrupted run ends."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    args = SCENE_ARGS + ["--warmup-strain", "0.2", "--strain", "1.5",
                         "--sample-interval", "0.02", "--checkpoint-every-strain", "0.05"]

    def command(out):
        return [sys.executable, "-m", "engine", "run"] + args + ["--out", str(out)]

    reference = tmp_path / "reference.nc"
    done = subprocess.run(command(reference) + ["--quiet"], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr

    out = tmp_path / "run.nc"
    checkpoint = Path(str(out) + ".checkpoint.npz")
    process = subprocess.Popen(command(out), env=env, cwd=ROOT,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 240
        while not checkpoint.exists() and process.poll() is None:
            assert time.monotonic() < deadline, "no checkpoint appeared"
            time.sleep(0.02)
        time.sleep(0.05)  # somewhere after the first checkpoint
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    assert process.returncode == -signal.SIGKILL or out.exists()
    if out.exists():
        pytest.skip("the run finished before it could be killed")
    _, _, meta = ckpt.load(checkpoint)
    saved_step = meta["run_step"]
    assert saved_step > 0 and saved_step % 50 == 0  # a whole strain interval
    resumed = subprocess.run(command(out), env=env, cwd=ROOT, capture_output=True,
                             text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"(step {saved_step} of 1700)" in resumed.stderr
    a, b = output.read_run(reference), output.read_run(out)
    assert b.attrs["resumed"] == 1
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


@pytest.mark.slow  # fresh engine processes
def test_sigterm_stops_cleanly_with_the_resume_code(tmp_path):
    """A cluster's SIGTERM before its time limit: checkpoint, exit 75."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = tmp_path / "run.nc"
    checkpoint = Path(str(out) + ".checkpoint.npz")
    command = [sys.executable, "-m", "engine", "run"] + SCENE_ARGS + [
        "--warmup-strain", "0.2", "--strain", "50", "--sample-interval", "0.02",
        "--checkpoint-every-strain", "0.05", "--out", str(out)]
    process = subprocess.Popen(command, env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 240
        while not checkpoint.exists() and process.poll() is None:
            assert time.monotonic() < deadline, "no checkpoint appeared"
            time.sleep(0.02)
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == EXIT_RESUME, err
    assert "stopped (signal SIGTERM)" in err and "Traceback" not in err
    assert not out.exists()
    assert ckpt.load(checkpoint)[2]["run_step"] >= 50


#: A progress line of a log (stderr not a terminal): local time, phase, strain,
#: steps, speed, elapsed and time left.
PROGRESS_LINE = re.compile(
    r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d (?P<phase>warm-up|production)(?P<done> done)?: "
    r"strain (?P<strain>[0-9.e+-]+)/0\.3 \([0-9.]+ %\), step (?P<step>\d+)/300, "
    r"[0-9.e+]+ particle-steps/s, elapsed \d+:\d\d:\d\d, (\d+:\d\d:\d\d|\?) left")
STAMP = r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d "


def test_progress_lines_in_a_log(capsys, tmp_path):
    """stderr not a terminal: a start line, a line per --progress-every
    (0: every chunk), one at the end of each phase, an end line."""
    out = tmp_path / "run.nc"
    status, _, err = run_main(SCENE_ARGS + SHORT_ARGS + [
        "--threads", "1", "--progress-every", "0", "--out", str(out)], capsys)
    assert status == 0, err
    lines = err.splitlines()
    assert re.fullmatch(
        STAMP + r"start: scene N = 64, alpha = 1, phi = 0\.62, gammadot = 0\.01, "
        r"mu = inf, .*, seed = 4; run warmup_strain = 0\.1, strain = 0\.2, "
        r"sample_interval = 0\.02, measure = stress,velocity,contacts,energy; "
        r"300 steps planned \(100 warm-up, 200 production: 10 samples, one every "
        r"20 steps\); fresh start; 1 thread\(s\)", lines[0]), lines[0]
    assert re.fullmatch(STAMP + rf"end: complete, wall time \d+:\d\d:\d\d, wrote "
                        rf"{re.escape(str(out))}: p = .*", lines[-1]), lines[-1]
    matches = [PROGRESS_LINE.fullmatch(line) for line in lines[1:-1]]
    assert all(matches), lines
    steps = [int(m["step"]) for m in matches]
    assert steps == sorted(steps) and len(steps) >= 10  # a line per chunk (>= 10 samples)
    done = [(m["phase"], int(m["step"])) for m in matches if m["done"]]
    assert done == [("warm-up", 100), ("production", 300)]
    assert all(m["phase"] == ("warm-up" if int(m["step"]) <= 100 else "production")
               for m in matches)

    # the default interval (minutes): only the start, the phase ends and the end
    status, _, err = run_main(SCENE_ARGS + SHORT_ARGS + [
        "--threads", "1", "--restart", "--out", str(out)], capsys)
    assert status == 0, err
    kinds = [line.split(" ", 2)[2].split(":")[0] for line in err.splitlines()]
    assert kinds == ["start", "warm-up done", "production done", "end"], err


def test_quiet_silences_even_explicit_progress_lines(capsys, tmp_path):
    status, out, err = run_main(SCENE_ARGS + SHORT_ARGS + [
        "--quiet", "--progress", "lines", "--progress-every", "0",
        "--out", str(tmp_path / "run.nc")], capsys)
    assert status == 0 and err == "" and out == ""


def test_progress_bar_is_redrawn_in_place(capsys, tmp_path):
    status, _, err = run_main(SCENE_ARGS + SHORT_ARGS + [
        "--progress", "bar", "--out", str(tmp_path / "run.nc")], capsys)
    assert status == 0, err
    assert err.startswith("start: scene N = 64")  # no time stamps on a terminal
    assert "\r" in err and "[" + "#" * 24 + "]" in err and "particle-steps/s" in err
    assert err.splitlines()[-1].startswith("end: complete")


@pytest.mark.parametrize("argv", [["--version"], ["run", "--version"]])
def test_version_prints_package_and_code_version(argv, capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 0
    printed = capsys.readouterr().out
    assert printed == f"shearjam {version('shearjam')} (code {ckpt.code_version()})\n"
    assert ckpt.source_hash()[:12] in printed
