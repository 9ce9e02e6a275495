"""A run split into segments (``python -m engine run --stop-at-fraction k/K``
and ``--resume-from``): each segment ends at its fixed step with the state
written to its output, the next one continues from it, and the run file at
the end is bit for bit that of one uninterrupted run. The workflow's side
(segments as jobs of the DAG) is tested in tests/test_cluster.py."""
from pathlib import Path

import numpy as np
import pytest

from engine import checkpoint as ckpt
from engine import output, run
from engine.cli import main
from engine.scene import Scene

#: A small spheroid scene (orientations carried through the segments): 80 steps.
SCENE = dict(N=64, alpha=1.02, phi=0.62, gammadot=1e-2, dt=0.1, seed=3)
SCENE_ARGS = ["--N", "64", "--alpha", "1.02", "--phi", "0.62", "--gammadot", "1e-2",
              "--dt", "0.1", "--seed", "3"]
RUN_ARGS = ["--warmup-strain", "0.02", "--strain", "0.06", "--sample-interval", "0.01",
            "--quiet"]


def run_main(args, capsys):
    try:
        status = main(["run"] + SCENE_ARGS + RUN_ARGS + args)
    except SystemExit as exit_:
        status = exit_.code
    return status, capsys.readouterr().err


def test_three_segments_end_bit_for_bit_where_one_run_ends(capsys, tmp_path):
    """Segments 1/3 and 2/3 stop at whole steps floor(k S / 3) and leave no
    working checkpoint; segment 2 is first interrupted (its own checkpoint
    then comes before --resume-from); the last segment writes the run file."""
    total = run.Schedule.of(Scene(**SCENE), run.RunSpec(
        warmup_strain=0.02, strain=0.06, sample_interval=0.01)).total_steps
    assert total == 80
    reference = tmp_path / "reference.nc"
    assert run_main(["--out", str(reference)], capsys)[0] == 0

    first, second, final = (tmp_path / "run.segment~1-of-3.npz",
                            tmp_path / "run.segment~2-of-3.npz", tmp_path / "run.nc")
    status, err = run_main(["--stop-at-fraction", "1/3", "--out", str(first)], capsys)
    assert status == 0, err
    assert ckpt.load(first)[2]["run_step"] == total // 3
    assert not run.default_checkpoint_path(first).exists()

    # segment 2 interrupted after 5 of its steps (as by its time limit) ...
    spec = run.RunSpec(warmup_strain=0.02, strain=0.06, sample_interval=0.01)
    stopped = run.execute(Scene(**SCENE), spec, second, run.RunOptions(resume_from=first,
                          segment_end=2 * total // 3, stop_after_steps=total // 3 + 5))
    assert stopped.status == "stopped" and not second.exists()
    working = run.default_checkpoint_path(second)
    assert ckpt.load(working)[2]["run_step"] == total // 3 + 5
    # ... and run again: it continues from its own checkpoint, not from segment 1
    status, err = run_main(["--stop-at-fraction", "2/3", "--resume-from", str(first),
                            "--out", str(second)], capsys)
    assert status == 0, err
    assert ckpt.load(second)[2]["run_step"] == 2 * total // 3
    assert not working.exists()

    status, err = run_main(["--resume-from", str(second), "--out", str(final)], capsys)
    assert status == 0, err
    assert not run.default_checkpoint_path(final).exists()
    a, b = output.read_run(reference), output.read_run(final)
    assert a.attrs["resumes"] == 0 and b.attrs["resumes"] == 3
    assert a.attrs["steps"] == b.attrs["steps"] == total
    assert set(a.data_vars) == set(b.data_vars)
    for name in ("final_pos", "final_quat", "final_vel", "final_omega", "p", "W"):
        assert name in a.data_vars, name
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    np.testing.assert_array_equal(a["strain"].values, b["strain"].values)


@pytest.mark.parametrize("args, message", [
    (["--stop-at-fraction", "3/3"], "0 < k < K"),
    (["--stop-at-fraction", "0/2"], "0 < k < K"),
    (["--stop-at-fraction", "1/0"], "0 < k < K"),
    (["--stop-at-fraction", "half"], "'half'"),
    (["--resume-from", "/nonexistent.npz"], "--resume-from /nonexistent.npz: no such file"),
])
def test_bad_segment_options_give_one_line_errors(args, message, capsys, tmp_path):
    status, err = run_main(args + ["--out", str(tmp_path / "run.nc")], capsys)
    assert status == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err


def test_resume_from_another_scene_is_refused(capsys, tmp_path):
    first = tmp_path / "a.segment~1-of-2.npz"
    assert run_main(["--stop-at-fraction", "1/2", "--out", str(first)], capsys)[0] == 0
    try:
        status = main(["run"] + SCENE_ARGS[:-1] + ["4"] + RUN_ARGS + [
            "--resume-from", str(first), "--out", str(tmp_path / "b.nc")])
    except SystemExit as exit_:
        status = exit_.code
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1, err
    assert "different scene: seed = 3 there, 4 here" in err
    assert not Path(tmp_path / "b.nc").exists()
