"""Trajectory files: schema, record/frame cadence, T1 log, reading back, resuming (split and
killed runs)."""

import datetime
import json
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

import vertexflow as vf
from conftest import T1_RUN, assert_same_trajectory, quiet_run
from vertexflow.cli import main
from vertexflow.config import RunConfig
from vertexflow.errors import TrajectoryError
from vertexflow.runner import simulation_from_config, build_tissue, model_from_config, resume_run
from vertexflow.io.trajectory import FORMAT, SCHEMA_VERSION, TrajectoryWriter, open_trajectory

#: The scalar series schema version 1 stores (spelled out: the table must keep them).
SCALAR_OBSERVABLES = ("step", "time", "strain", "beta", "q", "psi6", "Z", "k_T1", "n_T1", "energy",
                      "mean_area", "mean_perimeter", "rms_speed")


# --------------------------------------------------------------------------- schema
def test_schema_groups_datasets_and_attributes(t1_run):
    config, path = t1_run
    with h5py.File(path, "r") as f:
        assert {"frames", "observables", "t1"} <= set(f)
        attrs = f.attrs
        assert attrs["format"] == FORMAT == "vertexflow-trajectory"
        assert int(attrs["schema_version"]) == SCHEMA_VERSION == 2
        assert attrs["vertexflow_version"] == vf.__version__
        assert int(attrs["seed"]) == config.seed
        params = json.loads(attrs["params"])
        assert params == config.to_dict()
        assert set(params) == set(RunConfig.keys())
        model = json.loads(attrs["model"])
        assert model["beta"] == config.beta and model["shape_tensor"] == config.shape_tensor
        assert isinstance(json.loads(attrs["preparation"]), dict)
        assert bool(attrs["periodic"]) is True
        datetime.datetime.fromisoformat(str(attrs["created"]))

        tissue = vf.voronoi(config.cells, noise=config.noise, seed=config.seed)
        V, H = tissue.n_verts, tissue.n_half_edges
        fr = f["frames"]
        assert set(fr) == {"step", "time", "box", "positions", "halfedges", "counts", "cell_ids"}
        F = fr["step"].shape[0]
        assert F == config.steps // config.frame_every + 1
        assert fr["step"].dtype == np.int64 and fr["time"].dtype == np.float64
        assert fr["time"].shape == (F,)
        assert fr["box"].shape == (F, 3) and fr["box"].dtype == np.float64
        assert fr["positions"].shape == (F, V, 2) and fr["positions"].dtype == np.float64
        assert fr["halfedges"].shape == (F, H, 5) and fr["halfedges"].dtype == np.int32

        obs = f["observables"]
        R = obs["step"].shape[0]
        assert R == config.steps // config.record_every + 1
        assert set(obs) == set(SCALAR_OBSERVABLES) | {"stress"}
        for name in SCALAR_OBSERVABLES:
            assert obs[name].shape == (R,), name
            assert obs[name].dtype == (np.int64 if name in ("step", "n_T1") else np.float64), name
        assert obs["stress"].shape == (R, 2, 2) and obs["stress"].dtype == np.float64

        t1 = f["t1"]
        assert set(t1) == {"step", "time", "cells", "xy"}
        T = t1["step"].shape[0]
        assert T > 0
        assert t1["step"].dtype == np.int64 and t1["time"].shape == (T,)
        assert t1["time"].dtype == np.float64
        assert t1["cells"].shape == (T, 4) and np.issubdtype(t1["cells"].dtype, np.integer)
        assert t1["xy"].shape == (T, 2) and t1["xy"].dtype == np.float64
        # every series is resizable along its first axis
        for group in ("frames", "observables", "t1"):
            for ds in f[group].values():
                assert ds.maxshape[0] is None, ds.name


@pytest.mark.parametrize("steps, record_every, frame_every",
                         [(1000, 100, 500), (1030, 100, 200), (600, 50, 50)])
def test_records_and_frames_cadence(tmp_path, steps, record_every, frame_every):
    """Records every record_every steps, frames every frame_every steps, and the final
    state of the run always both a record and a frame (defect 6 of issue 9)."""
    config = RunConfig(cells=100, steps=steps, seed=4, record_every=record_every,
                       frame_every=frame_every)
    quiet_run(config, tmp_path / "run.h5")
    with open_trajectory(tmp_path / "run.h5") as traj:
        obs = traj.observables
        np.testing.assert_array_equal(obs["step"], np.union1d(np.arange(0, steps + 1, record_every), [steps]))
        np.testing.assert_array_equal(traj.frame_steps, np.union1d(np.arange(0, steps + 1, frame_every), [steps]))
        np.testing.assert_allclose(traj.frame_times, traj.frame_steps * config.dt, rtol=1e-12)
        np.testing.assert_allclose(obs["time"], obs["step"] * config.dt, rtol=1e-12)
        assert traj.n_frames == len(traj.frame_steps)


def test_cadence_of_t1_run(t1_run):
    config, path = t1_run
    with open_trajectory(path) as traj:
        np.testing.assert_array_equal(traj.observables["step"],
                                      np.arange(0, config.steps + 1, config.record_every))
        np.testing.assert_array_equal(traj.frame_steps,
                                      np.arange(0, config.steps + 1, config.frame_every))


# --------------------------------------------------------------------------- reading back
def _simulate_with_writer(path, config):
    """Run ``config`` with Simulation + TrajectoryWriter directly; return the simulation."""
    tissue = build_tissue(config)
    model = model_from_config(config)
    sim = simulation_from_config(tissue, config)
    with TrajectoryWriter.create(path, tissue, model, config.to_dict(), config.seed,
                                 config.frame_every) as writer:
        sim.run(config.steps, writers=[writer])
    return sim


def test_last_frame_is_valid_and_equals_the_final_state(tmp_path):
    """frame(-1) is the state a resume continues from: it must be the simulated state,
    bit for bit, including the boundary-walk start of every cell (cell_he)."""
    config = RunConfig(**{**T1_RUN, "steps": 2000, "prepare": False})
    sim = _simulate_with_writer(tmp_path / "run.h5", config)
    live = sim.tissue
    with open_trajectory(tmp_path / "run.h5") as traj:
        assert traj.n_frames == config.steps // config.frame_every + 1
        assert traj.observables["n_T1"][-1] > 0, "this case should make T1 flips"
        assert int(traj.frame_steps[-1]) == sim.step == config.steps
        tissue = traj.frame(-1)
        assert isinstance(tissue, vf.Tissue)
        tissue.validate()
        assert tissue.n_cells == config.cells and tissue.box.periodic and traj.periodic
        for name in ("positions", "he_src", "he_tgt", "he_cell", "he_next", "he_prev",
                     "he_twin", "cell_he"):
            assert np.array_equal(getattr(tissue, name), getattr(live, name)), name
        assert (tissue.box.Lx, tissue.box.Ly, tissue.box.strain) == \
            (live.box.Lx, live.box.Ly, live.box.strain)
        with h5py.File(tmp_path / "run.h5", "r") as f:
            if "checkpoint" in f:  # older schema: a separate checkpoint of the last record
                cp = f["checkpoint"]
                np.testing.assert_array_equal(tissue.positions, cp["positions"][...])
        # every stored frame is a valid tissue; negative and positive indices agree
        for i in range(traj.n_frames):
            traj.frame(i).validate()
        np.testing.assert_array_equal(traj.frame(0).positions, traj.frame(-traj.n_frames).positions)
        with pytest.raises(IndexError, match="out of range"):
            traj.frame(traj.n_frames)


def test_observables_consistent(t1_run):
    config, path = t1_run
    with open_trajectory(path) as traj:
        obs = traj.observables
        R = len(obs["step"])
        assert set(obs) == set(SCALAR_OBSERVABLES) | {"stress"}
        for name, values in obs.items():
            assert values.shape[0] == R, name
            assert np.all(np.isfinite(values)), name
        assert obs["stress"].shape == (R, 2, 2)
        np.testing.assert_array_equal(obs["stress"][:, 0, 1], obs["stress"][:, 1, 0])
        assert np.all(np.diff(obs["step"]) == config.record_every)
        assert np.all((obs["q"] >= 0) & (obs["q"] < 1))
        assert np.all((obs["psi6"] >= 0) & (obs["psi6"] <= 1 + 1e-12))
        assert np.all(obs["Z"] >= 3 - 1e-12)
        np.testing.assert_allclose(obs["mean_area"], obs["mean_area"][0], rtol=1e-9)  # box area fixed
        last = traj.last_observables()
        assert last["step"] == config.steps and isinstance(last["n_T1"], int)
        assert np.asarray(last["stress"]).shape == (2, 2)


def test_t1_log(t1_run):
    config, path = t1_run
    with open_trajectory(path) as traj:
        log = traj.t1_log
        obs = traj.observables
        T = len(log.step)
        assert T > 0, "the voronoi beta = 0.45 run should make T1 flips"
        assert log.cells.shape == (T, 4) and log.xy.shape == (T, 2)
        assert log.time.shape == (T,)
        assert obs["n_T1"][-1] == T
        assert obs["n_T1"][0] == 0
        # n_T1 at a record counts the flips made before it (flips logged at step s happen
        # during s -> s + 1)
        expected = [int(np.count_nonzero(log.step < s)) for s in obs["step"]]
        np.testing.assert_array_equal(obs["n_T1"], expected)
        assert np.all(np.diff(log.step) >= 0)
        assert log.step.min() >= 0 and log.step.max() < config.steps
        np.testing.assert_allclose(log.time, log.step * config.dt, rtol=1e-12)
        assert log.cells.min() >= 0 and log.cells.max() < config.cells
        assert np.all(log.cells[:, 0] != log.cells[:, 1])
        assert np.all(log.cells[:, 2] != log.cells[:, 3])
        assert np.all(np.isfinite(log.xy))
        assert np.any(obs["k_T1"] > 0)


def test_hexagonal_run_without_t1s_has_empty_log(hex_run):
    _, path = hex_run
    with open_trajectory(path) as traj:
        log = traj.t1_log
        assert log.step.shape == (0,) and log.cells.shape == (0, 4)
        assert np.all(traj.observables["n_T1"] == 0)


# --------------------------------------------------------------------------- resume
def test_resume_split_run_hexagonal_is_bitwise_identical(tmp_path):
    config = RunConfig(cells=100, steps=3000, seed=8, record_every=100, frame_every=500)
    quiet_run(config, tmp_path / "full.h5")
    quiet_run(config.replace(steps=1500), tmp_path / "split.h5")
    result = resume_run(tmp_path / "split.h5", steps=3000, progress=False)
    assert result.observables["step"] == 3000
    with open_trajectory(tmp_path / "full.h5") as a, open_trajectory(tmp_path / "split.h5") as b:
        assert b.params == a.params
        assert_same_trajectory(a, b)


def test_resume_split_run_with_t1s_is_bitwise_identical(tmp_path, t1_run):
    config, full = t1_run
    quiet_run(config.replace(steps=1500), tmp_path / "split.h5")
    with open_trajectory(tmp_path / "split.h5") as b:
        assert b.observables["n_T1"][-1] > 0, "the first half should already have T1s"
    resume_run(tmp_path / "split.h5", steps=config.steps, progress=False)
    with open_trajectory(full) as a, open_trajectory(tmp_path / "split.h5") as b:
        assert b.params == a.params
        assert_same_trajectory(a, b)


def test_resume_of_finished_run_changes_nothing(tmp_path, hex_run):
    config, path = hex_run
    copy = tmp_path / "copy.h5"
    shutil.copy(path, copy)
    result = resume_run(copy, progress=False)
    assert result.observables["step"] == config.steps
    with open_trajectory(path) as a, open_trajectory(copy) as b:
        assert_same_trajectory(a, b)


def test_resume_to_fewer_steps_than_stored_is_refused(tmp_path, hex_run):
    _, path = hex_run
    copy = tmp_path / "copy.h5"
    shutil.copy(path, copy)
    with pytest.raises(TrajectoryError, match="already at step 500"):
        resume_run(copy, steps=100, progress=False)


@pytest.fixture
def sparse_frames(tmp_path):
    """A finished 500-step run whose only frame is step 0 (frame_every > steps)."""
    config = RunConfig(cells=100, steps=500, seed=6, record_every=100, frame_every=1000)
    path = tmp_path / "sparse.h5"
    quiet_run(config, path)
    reference = tmp_path / "reference.h5"
    shutil.copy(path, reference)
    return path, reference


def test_resume_of_finished_run_with_sparse_frames_changes_nothing(sparse_frames):
    path, reference = sparse_frames
    resume_run(path, progress=False)
    with open_trajectory(reference) as a, open_trajectory(path) as b:
        assert b.params == a.params
        assert_same_trajectory(a, b)


def test_resume_to_fewer_steps_than_recorded_is_refused_with_sparse_frames(sparse_frames):
    """The run has records up to step 500 but its last frame is step 0: asking for 100
    steps must be refused, not silently cut the finished run back to step 100."""
    path, reference = sparse_frames
    with pytest.raises(TrajectoryError, match="already at step 500"):
        resume_run(path, steps=100, progress=False)
    with open_trajectory(reference) as a, open_trajectory(path) as b:
        assert b.params == a.params
        assert_same_trajectory(a, b)


def _wait_for_records(path, n_records, timeout=30.0):
    """Poll ``path`` with open_trajectory until it holds ``n_records`` records."""
    start = time.monotonic()
    while time.monotonic() - start < timeout:
        try:
            with open_trajectory(path) as traj:
                if traj.observables["step"].shape[0] >= n_records:
                    return
        except (TrajectoryError, OSError, KeyError):
            pass  # not created yet, or being created
        time.sleep(0.05)
    raise AssertionError(f"{path} did not reach {n_records} records within {timeout} s")


def test_killed_run_is_readable_and_resumes_to_the_uninterrupted_result(tmp_path, capsys):
    killed, ref = tmp_path / "killed.h5", tmp_path / "ref.h5"
    common = ["--cells", "100", "--seed", "2", "--record-every", "50", "--frame-every", "100",
              "--quiet"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "vertexflow.cli", "run", "--out", str(killed), "--steps",
         "1000000", *common],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _wait_for_records(killed, 4)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL

    # the killed file opens and reads
    with open_trajectory(killed) as traj:
        steps = traj.observables["step"]
        assert len(steps) >= 4 and steps[0] == 0
        assert traj.params["steps"] == 1000000
        tissue = traj.frame(-1)
        tissue.validate()
        traj.t1_log
        last_frame = int(traj.frame_steps[-1])
    assert last_frame >= 100 and last_frame % 100 == 0

    target = last_frame + 500
    assert main(["run", "--out", str(killed), "--resume", "--steps", str(target),
                 "--quiet"]) == 0, capsys.readouterr().err
    assert main(["run", "--out", str(ref), "--steps", str(target), *common]) == 0
    capsys.readouterr()
    with open_trajectory(ref) as a, open_trajectory(killed) as b:
        assert b.params == a.params
        np.testing.assert_array_equal(b.observables["step"], np.arange(0, target + 1, 50))
        assert_same_trajectory(a, b)


def test_a_file_with_the_old_parameter_keys_resumes_bitwise(tmp_path, t1_run):
    """Files of earlier versions store ka, kp, a0, p0; they are read and resumed."""
    config, full = t1_run
    path = tmp_path / "legacy.h5"
    quiet_run(config.replace(steps=1500), path)
    with h5py.File(path, "r+") as f:
        params = json.loads(f.attrs["params"])
        old = {"K_A": "ka", "K_P": "kp", "A0": "a0", "P0": "p0"}
        f.attrs["params"] = json.dumps({old.get(k, k): v for k, v in params.items()})
    with open_trajectory(path) as traj:
        assert "p0" in traj.params and RunConfig.from_dict(traj.params).P0 == config.P0
    resume_run(path, steps=config.steps, overrides={"P0": config.P0})
    with open_trajectory(full) as a, open_trajectory(path) as b:
        assert_same_trajectory(a, b)


def test_writer_refuses_a_frame_interval_that_is_not_a_multiple_of_the_records(tmp_path):
    config = RunConfig(cells=100, steps=300, seed=1, record_every=300, frame_every=300)
    tissue = build_tissue(config)
    sim = simulation_from_config(tissue, config)
    with TrajectoryWriter.create(tmp_path / "w.h5", tissue, sim.model, config.to_dict(),
                                 config.seed, frame_every=1000) as writer:
        with pytest.raises(vf.ParameterError, match="frame_every = 1000 is not a multiple"):
            sim.run(300, writers=[writer])
        assert sim.step == 0  # refused before any step
