"""Tests of engine/run/, engine/output.py and engine/checkpoint.py: the run
file, split runs, refused checkpoints, starting from another run, the
kernels compiled before the clock starts, and the power balance of steady
shear (docs/model.md eq. (5.19))."""
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from engine import Scene, System
from engine import checkpoint as ckpt
from engine import measure, output, run
from engine.prepare import initial_state
from engine.run import driver, saving

#: Small scenes at a high shear rate: 1000 steps per unit strain.
SPHERE = Scene(N=64, alpha=1.0, phi=0.62, gammadot=1e-2, dt=0.1, seed=2)
SPHEROID = SPHERE.replace(alpha=1.5)
#: Long enough for steady state and ~150 samples of the production window.
STEADY = run.RunSpec(warmup_strain=1.0, strain=3.0, sample_interval=0.02)
SHORT = run.RunSpec(warmup_strain=0.1, strain=0.2, sample_interval=0.02)

SUMMARY_NAMES = ["p", "sigma", "eta", "v", "w", "v_over_w", "W", "wz_over_gammadot",
                 "frac_T", "frac_X", "frac_R", "gRT", "vC_over_gammadot", "z",
                 "power_in", "power_dissipated"]
GLOBAL_ATTRS = list(Scene().as_dict()) + [
    "code_version", "numba_version", "wall_time", "steps", "particle_steps_per_second",
    "preparation_time", "compile_time", "stepping_time", "stepping_cpu_time", "cpu_time",
    "start_strain", "end_strain", "resumed", "warmup_strain", "production_strain",
    "sample_interval", "measure", "init_from"]


def _start(scene):
    """An unrelaxed random start (FIRE relaxation is slow and not needed here:
    the warm-up removes the overlaps)."""
    return initial_state(scene, relax_overlaps=False)


@pytest.fixture(scope="module")
def spheroid_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("spheroid") / "run.nc"
    outcome = run.execute(SPHEROID, STEADY, out,
                          run.RunOptions(initial_state=_start(SPHEROID)))
    return outcome


@pytest.fixture(scope="module")
def sphere_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sphere") / "run.nc"
    return run.execute(SPHERE, STEADY, out, run.RunOptions(initial_state=_start(SPHERE)))


def test_run_file_has_every_variable_and_attribute(spheroid_run):
    outcome = spheroid_run
    assert outcome.status == "complete" and not outcome.checkpoint.exists()
    ds = output.read_run(outcome.out)
    for name in SUMMARY_NAMES + ["power_balance", "elastic_energy", "kinetic_energy"]:
        for var in (name, f"{name}_err"):
            assert var in ds, var
            assert ds[var].shape == ()
        value, error, _, _ = outcome.summary[name]
        assert float(ds[name]) == value and float(ds[f"{name}_err"]) == error
        assert np.isfinite(value) and error > 0, name
    for name in measure.series_names(SPHEROID, "all"):
        var = ds[f"{name}_series"]
        assert var.dims[0] == "strain"
        np.testing.assert_array_equal(var.values, outcome.series[name])
    np.testing.assert_array_equal(ds["strain"].values, outcome.strain)
    assert ds.sizes["strain"] == 150
    assert ds["strain"].values[0] == pytest.approx(1.02)
    assert ds["strain"].values[-1] == pytest.approx(4.0)
    for var in ds.variables.values():
        assert "units" in var.attrs and "long_name" in var.attrs, var.name
    for name in GLOBAL_ATTRS:
        assert name in ds.attrs, name
    for name, value in SPHEROID.as_dict().items():
        assert ds.attrs[name] == value, name
    assert ds.attrs["resumed"] == 0 and ds.attrs["steps"] == 4000
    assert ds.attrs["end_strain"] == pytest.approx(4.0)
    assert ds.attrs["code_version"] == ckpt.code_version()
    assert ds.attrs["particle_steps_per_second"] > 0
    system = outcome.system
    np.testing.assert_array_equal(ds["final_pos"].values, system.pos)
    np.testing.assert_array_equal(ds["final_vel"].values, system.vel)
    np.testing.assert_array_equal(ds["final_omega"].values, system.omega)
    np.testing.assert_array_equal(ds["final_quat"].values, system.quat)
    assert float(ds["final_offset"]) == system.offset


def _assert_power_balance(outcome):
    s = outcome.summary
    balance, error, block, _ = s["power_balance"]
    power_in = s["power_in"][0]
    print(f"power_in = {power_in:.5g} +- {s['power_in'][1]:.2g}, dissipated = "
          f"{s['power_dissipated'][0]:.5g} +- {s['power_dissipated'][1]:.2g}, "
          f"difference {balance:.3g} +- {error:.2g} (block {block})")
    assert power_in > 0
    assert 0 < error < 0.1 * power_in
    assert abs(balance) < 3 * error


def test_power_balance_spheres(sphere_run):
    """Time-averaged sigma gammadot V equals the dissipation sum k_d |vC|^2."""
    _assert_power_balance(sphere_run)
    assert np.isnan(sphere_run.summary["W"][0])


def test_power_balance_spheroids(spheroid_run):
    _assert_power_balance(spheroid_run)


def _same_state(a, b):
    sa, sb = a.state(), b.state()
    assert set(sa) == set(sb)
    for name in sa:
        np.testing.assert_array_equal(np.asarray(sa[name]), np.asarray(sb[name]),
                                      err_msg=name)


def test_split_run_equals_continuous_run_bit_for_bit(tmp_path):
    start = _start(SPHEROID)
    whole = run.execute(SPHEROID, SHORT, tmp_path / "whole.nc",
                        run.RunOptions(initial_state=start))
    split_out = tmp_path / "split.nc"
    first = run.execute(SPHEROID, SHORT, split_out,  # stopped inside the warm-up
                        run.RunOptions(initial_state=start, stop_after_steps=55))
    assert first.status == "stopped" and first.checkpoint.exists()
    assert not split_out.exists()
    second = run.execute(SPHEROID, SHORT, split_out,  # stopped inside the production
                         run.RunOptions(initial_state=start, stop_after_steps=213))
    assert second.status == "stopped" and len(second.strain) == 5
    third = run.execute(SPHEROID, SHORT, split_out, run.RunOptions(initial_state=start))
    assert third.status == "complete" and not third.checkpoint.exists()
    _same_state(whole.system, third.system)
    for name in whole.series:
        np.testing.assert_array_equal(whole.series[name], third.series[name])
    assert whole.summary == third.summary or all(
        np.array_equal(whole.summary[k], third.summary[k], equal_nan=True)
        for k in whole.summary)
    a, b = output.read_run(whole.out), output.read_run(split_out)
    assert a.attrs["resumed"] == 0 and b.attrs["resumed"] == 1 and b.attrs["resumes"] == 2
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_measuring_less_follows_the_same_trajectory(tmp_path):
    start = _start(SPHERE)
    full = run.execute(SPHERE, SHORT, tmp_path / "full.nc",
                       run.RunOptions(initial_state=start))
    spec = run.RunSpec(warmup_strain=0.1, strain=0.2, sample_interval=0.02,
                       measure=("velocity",))
    less = run.execute(SPHERE, spec, tmp_path / "less.nc",
                       run.RunOptions(initial_state=start))
    _same_state(full.system, less.system)
    np.testing.assert_array_equal(full.series["v2"], less.series["v2"])
    ds = output.read_run(less.out)
    assert "v" in ds and "p" not in ds and "p_series" not in ds and "z" not in ds
    assert ds.attrs["measure"] == "velocity"


@pytest.fixture
def stopped_run(tmp_path):
    """A sphere run stopped after 60 steps, with its checkpoint."""
    out = tmp_path / "run.nc"
    start = _start(SPHERE)
    outcome = run.execute(SPHERE, SHORT, out,
                          run.RunOptions(initial_state=start, stop_after_steps=60))
    assert outcome.status == "stopped"
    return out, outcome.checkpoint, start


def test_truncated_and_corrupt_checkpoints_are_refused(stopped_run):
    out, checkpoint, start = stopped_run
    data = checkpoint.read_bytes()
    good = checkpoint.with_name("good.npz")
    shutil.copy(checkpoint, good)
    checkpoint.write_bytes(data[: len(data) // 2])
    with pytest.raises(ckpt.CheckpointError, match=r"unreadable.*--restart"):
        run.execute(SPHERE, SHORT, out, run.RunOptions(initial_state=start))
    # flip bytes inside the payload of the velocity array and of the metadata
    with zipfile.ZipFile(good) as archive:
        offsets = {info.filename: info.header_offset for info in archive.infolist()}
    for member in ("state/vel.npy", "meta.npy"):
        corrupt = bytearray(data)
        at = offsets[member] + 400
        corrupt[at:at + 8] = bytes(b ^ 0xFF for b in corrupt[at:at + 8])
        checkpoint.write_bytes(bytes(corrupt))
        with pytest.raises(ckpt.CheckpointError,
                           match=f"checkpoint {checkpoint} is (unreadable|corrupt)"):
            run.execute(SPHERE, SHORT, out, run.RunOptions(initial_state=start))
    checkpoint.write_bytes(b"")
    with pytest.raises(ckpt.CheckpointError, match="unreadable"):
        run.execute(SPHERE, SHORT, out, run.RunOptions(initial_state=start))
    # a valid checkpoint whose arrays were altered: checksum
    state, series, meta = ckpt.load(good)
    meta_copy = dict(meta)
    state["pos"] = state["pos"] + 1e-12
    arrays_checksum = meta_copy.pop("checksum")
    ckpt.save(checkpoint, state, series, meta_copy)
    assert ckpt.load(checkpoint)[2]["checksum"] != arrays_checksum
    shutil.copy(good, checkpoint)
    assert run.execute(SPHERE, SHORT, out,
                       run.RunOptions(initial_state=start)).status == "complete"


def test_checkpoint_of_another_scene_spec_or_code_is_refused(stopped_run, monkeypatch):
    out, checkpoint, start = stopped_run
    with pytest.raises(ckpt.CheckpointError,
                       match=r"different scene: phi = 0.62 there, 0.6 here"):
        run.execute(SPHERE.replace(phi=0.6), SHORT, out,
                    run.RunOptions(initial_state=start))
    with pytest.raises(ckpt.CheckpointError,
                       match=r"different run specification: strain = 0.2 there, 0.3"):
        run.execute(SPHERE, run.RunSpec(warmup_strain=0.1, strain=0.3,
                                        sample_interval=0.02), out,
                    run.RunOptions(initial_state=start))
    other_start = dict(start, pos=start["pos"] + 0.01)
    with pytest.raises(ckpt.CheckpointError, match="different initial state"):
        run.execute(SPHERE, SHORT, out, run.RunOptions(initial_state=other_start))
    monkeypatch.setattr(ckpt, "source_hash", lambda: "0" * 64)
    with pytest.raises(ckpt.CheckpointError, match=r"another code version|code version"):
        run.execute(SPHERE, SHORT, out, run.RunOptions(initial_state=start))
    monkeypatch.undo()
    # --restart starts over and replaces the checkpoint
    outcome = run.execute(SPHERE.replace(phi=0.6), SHORT, out,
                          run.RunOptions(restart=True, initial_state=start))
    assert outcome.status == "complete" and output.read_run(out).attrs["phi"] == 0.6


def test_existing_output_is_not_overwritten_without_restart(tmp_path):
    out = tmp_path / "run.nc"
    out.write_text("x")
    with pytest.raises(run.RunError, match="already exists.*--restart"):
        run.execute(SPHERE, SHORT, out)


def test_bad_run_specifications_are_refused():
    with pytest.raises(run.RunError, match="strain"):
        run.RunSpec(strain=0.0)
    with pytest.raises(run.RunError, match="sample_interval"):
        run.RunSpec(strain=1.0, sample_interval=2.0)
    with pytest.raises(run.RunError, match="unknown measurement group"):
        run.RunSpec(measure="bogus")
    with pytest.raises(run.RunError, match="gammadot > 0"):
        run.Schedule.of(SPHERE.replace(gammadot=0.0), SHORT)


def test_schedule_is_in_whole_steps():
    schedule = run.Schedule.of(SPHERE, SHORT)
    assert (schedule.warmup_steps, schedule.sample_steps, schedule.samples) == (100, 20, 10)
    assert schedule.total_steps == 300


def test_init_from_an_earlier_run(sphere_run, tmp_path):
    slower = SPHERE.replace(gammadot=5e-3)
    spec = run.RunSpec(warmup_strain=0.05, strain=0.1, sample_interval=0.05)
    outcome = run.execute(slower, spec, tmp_path / "slow.nc",
                          run.RunOptions(init_from=sphere_run.out))
    ds = output.read_run(outcome.out)
    assert ds.attrs["init_from"] == str(sphere_run.out.resolve())
    assert ds.attrs["init_from_gammadot"] == SPHERE.gammadot
    assert ds.attrs["init_velocity_scale"] == 0.5
    assert len(ds.attrs["init_from_sha256"]) == 64
    assert ds.attrs["start_strain"] == pytest.approx(4.0)
    assert ds.attrs["end_strain"] == pytest.approx(4.15)
    with pytest.raises(run.RunError, match=r"its N = 64 differs"):
        run.execute(Scene(N=128, phi=0.62, gammadot=1e-2), spec, tmp_path / "x.nc",
                    run.RunOptions(init_from=sphere_run.out))
    bad = tmp_path / "bad.nc"
    bad.write_bytes(b"not a netcdf file")
    with pytest.raises(output.OutputError, match="cannot read"):
        run.execute(slower, spec, tmp_path / "y.nc", run.RunOptions(init_from=bad))


def test_checkpoint_intervals_in_strain_and_wall_time(tmp_path, monkeypatch):
    saved_steps = []
    real_save = ckpt.save

    def counting_save(path, state, series, meta):
        saved_steps.append(meta["run_step"])
        real_save(path, state, series, meta)

    monkeypatch.setattr(ckpt, "save", counting_save)
    start = _start(SPHERE)
    spec = run.RunSpec(warmup_strain=0.1, strain=0.2, sample_interval=0.02,
                       checkpoint_every_seconds=float("inf"),
                       checkpoint_every_strain=0.05)
    run.execute(SPHERE, spec, tmp_path / "a.nc", run.RunOptions(initial_state=start))
    assert saved_steps == [50, 100, 150, 200, 250]
    saved_steps.clear()
    spec = run.RunSpec(warmup_strain=0.1, strain=0.2, sample_interval=0.02,
                       checkpoint_every_seconds=1e-9)
    outcome = run.execute(SPHERE, spec, tmp_path / "b.nc",
                          run.RunOptions(initial_state=start))
    assert len(saved_steps) >= 10  # after every chunk
    assert not outcome.checkpoint.exists()


def test_two_processes_never_run_the_same_output(tmp_path):
    out = tmp_path / "run.nc"
    held = saving.lock_output(out)  # as another process would hold it
    try:
        with pytest.raises(run.RunError, match="another process is running"):
            run.execute(SPHERE, SHORT, out, run.RunOptions(initial_state=_start(SPHERE)))
    finally:
        held.close()
    assert run.execute(SPHERE, SHORT, out,
                       run.RunOptions(initial_state=_start(SPHERE))).status == \
        "complete"


def test_fixed_strain_rule_follows_the_schedule():
    """The run loop's warm-up/production decision (``run.FixedStrain``, the
    seam for accuracy-driven stopping) reproduces the schedule: production
    starts at the end of the warm-up, and the run is over after its
    samples."""
    schedule = run.Schedule.of(SPHERE, SHORT)
    rule = run.FixedStrain(schedule)
    assert schedule.warmup_steps == 100 and schedule.total_steps == 300

    class At:
        def __init__(self, step):
            self.step = step

    assert rule.production_start(At(0)) is None
    assert rule.production_start(At(99)) is None
    assert rule.production_start(At(100)) == 100 == rule.production_start(At(250))
    assert not rule.production_over(At(299)) and rule.production_over(At(300))


def test_prepare_does_not_import_system():
    """engine/prepare.py and engine/system.py do not import each other:
    ``System.create`` passes itself to the relaxation, and relaxing without
    it is refused."""
    import ast
    from pathlib import Path

    source = Path(__file__).resolve().parent.parent / "engine" / "prepare.py"
    modules = set()
    for node in ast.walk(ast.parse(source.read_text())):
        if isinstance(node, ast.ImportFrom):
            modules.add(node.module)
        elif isinstance(node, ast.Import):
            modules.update(alias.name for alias in node.names)
    assert modules and not {"system", "engine.system", "engine"} & modules, modules
    with pytest.raises(TypeError, match="system_type"):
        initial_state(SPHERE)


def test_compiling_first_leaves_the_state_and_the_trajectory_as_they_are(tmp_path,
                                                                          monkeypatch):
    """The driver compiles the loop's kernels on a copy of the state before
    its first step (``System.compile_kernels``, docs/run-driver.md): the
    system is not touched, and a run without that step has the same bits."""
    start = _start(SPHEROID)
    system = System(SPHEROID, start)
    before = system.state()
    system.compile_kernels()
    after = system.state()
    assert all(np.array_equal(before[name], after[name]) for name in before)
    compiled = run.execute(SPHEROID, SHORT, tmp_path / "compiled.nc",
                           run.RunOptions(initial_state=start))
    assert compiled.attrs["compile_time"] > 0
    monkeypatch.setattr(driver, "_compile_kernels", lambda system, groups: None)
    lazy = run.execute(SPHEROID, SHORT, tmp_path / "lazy.nc",
                       run.RunOptions(initial_state=start))
    a, b = output.read_run(compiled.out), output.read_run(lazy.out)
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name


#: A tiny run in a fresh process; prints its cost attributes and a hash of
#: its final positions.
TINY_RUN = """
import hashlib, json, sys
from engine import Scene, run
from engine.prepare import initial_state
scene = Scene(N=64, alpha=1.0, phi=0.62, gammadot=1e-2, dt=0.1, seed=2,
              integrator="verlet")
spec = run.RunSpec(warmup_strain=0.05, strain=0.1, sample_interval=0.02,
                   measure=("stress",))
start = initial_state(scene, relax_overlaps=False)
outcome = run.execute(scene, spec, sys.argv[1], run.RunOptions(initial_state=start))
print(json.dumps({name: outcome.attrs[name] for name in
                  ("compile_time", "stepping_cpu_time", "stepping_time")}
                 | {"pos": hashlib.sha256(outcome.system.pos.tobytes()).hexdigest()}))
"""


@pytest.mark.slow
def test_compilation_is_not_counted_as_stepping(tmp_path):
    """From an empty numba cache a tiny run compiles for seconds; that time
    is its ``compile_time``, and its stepping CPU time is a small fraction
    of it (before, the first chunk's compilation counted as stepping). A
    second run loads the kernels from the cache, and ends in the same bits."""
    repo = Path(__file__).resolve().parents[1]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), NUMBA_NUM_THREADS="1",
               PYTHONPATH=os.pathsep.join([str(repo), os.environ.get("PYTHONPATH", "")]))

    def tiny_run(name):
        done = subprocess.run([sys.executable, "-c", TINY_RUN, str(tmp_path / name)],
                              env=env, cwd=repo, capture_output=True, text=True,
                              timeout=1800)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout.strip().splitlines()[-1])

    cold, warm = tiny_run("cold.nc"), tiny_run("warm.nc")
    assert cold["compile_time"] > 0 and warm["compile_time"] > 0
    assert cold["stepping_cpu_time"] < 0.1 * cold["compile_time"], cold
    assert warm["compile_time"] < cold["compile_time"], (cold, warm)
    assert cold["pos"] == warm["pos"]

