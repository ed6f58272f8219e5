"""Errors: every refused input and every failure raises a vertexflow error whose message
names the problem (checked both through the API and through the command line)."""

import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest

import vertexflow as vf
import vertexflow.defaults as defaults
from conftest import quiet_run, run_cli
from vertexflow.config import RunConfig
from vertexflow.errors import (MeshError, ParameterError, SimulationError, TrajectoryError,
                               VertexflowError)
from vertexflow.defaults import MAX_STABLE_DT
from vertexflow.dynamics import Simulation
from vertexflow.io.trajectory import TrajectoryWriter, open_trajectory

SHAPES = "edge, vertex_inertia, area_inertia"


@pytest.fixture(scope="module")
def trajectory_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("err") / "good.h5"
    quiet_run(RunConfig(cells=100, steps=300, seed=2, record_every=50, frame_every=100), path)
    return path


def _tissue():
    return vf.voronoi(100, seed=1)


# --------------------------------------------------------------------------- dt
@pytest.mark.parametrize("dt", [-0.01, 0.0, float("nan"), float("inf")])
def test_non_positive_or_non_finite_dt(dt):
    with pytest.raises(ParameterError, match=r"dt = .*expected a finite number > 0"):
        Simulation(_tissue(), vf.VertexModel(beta=0.3), dt=dt)


def test_negative_dt_in_config_and_cli(tmp_path, capsys):
    with pytest.raises(ParameterError, match=r"dt = -0\.01; expected a finite number > 0"):
        RunConfig(dt=-0.01)
    code, _, err = run_cli(capsys, "run", "--out", tmp_path / "x.h5", "--cells", "100",
                           "--dt", "-0.01", "--quiet")
    assert code == 2
    assert "dt = -0.01" in err and "> 0" in err and "Traceback" not in err
    assert not (tmp_path / "x.h5").exists()


def test_dt_too_large():
    assert MAX_STABLE_DT == 0.1
    Simulation(_tissue(), vf.VertexModel(beta=0.3), dt=MAX_STABLE_DT)  # the limit itself is fine
    with pytest.raises(ParameterError, match=r"dt = 0\.2 is too large.*dt <= 0\.1"):
        Simulation(_tissue(), vf.VertexModel(beta=0.3), dt=0.2)


def test_dt_limit_scales_with_gamma_and_moduli():
    # the limit is MAX_STABLE_DT gamma / (K_A A0)
    Simulation(_tissue(), vf.VertexModel(beta=0.3), dt=0.15, gamma=2.0)
    with pytest.raises(ParameterError, match=r"too large.*dt <= 0\.2"):
        Simulation(_tissue(), vf.VertexModel(beta=0.3), dt=0.25, gamma=2.0)
    with pytest.raises(ParameterError, match=r"too large.*dt <= 0\.05"):
        Simulation(_tissue(), vf.VertexModel(beta=0.3, K_A=2.0), dt=0.08)


def test_dt_too_large_on_the_command_line(tmp_path, capsys):
    code, _, err = run_cli(capsys, "run", "--out", tmp_path / "x.h5", "--cells", "100",
                           "--steps", "10", "--dt", "0.5", "--no-prepare", "--quiet")
    assert code == 2
    assert "dt = 0.5 is too large" in err and "dt <= 0.1" in err
    assert not (tmp_path / "x.h5").exists()


# --------------------------------------------------------------------------- cells, shape tensor
@pytest.mark.parametrize("cells", [0, -5])
def test_cells_below_one(cells, tmp_path, capsys):
    with pytest.raises(ParameterError, match=rf"cells = {cells}; expected an integer >= 1"):
        RunConfig(cells=cells)
    code, _, err = run_cli(capsys, "run", "--out", tmp_path / "x.h5", "--cells", cells, "--quiet")
    assert code == 2 and f"cells = {cells}" in err and ">= 1" in err
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize("builder", [vf.hexagonal, vf.voronoi])
def test_builders_refuse_zero_cells(builder):
    with pytest.raises(ParameterError, match=r"n_cells = 0; expected an integer >= \d"):
        builder(0)


def test_unknown_shape_tensor(tmp_path, capsys):
    with pytest.raises(ParameterError, match=rf"unknown shape tensor 'foo'; valid ones are {SHAPES}"):
        vf.VertexModel(shape_tensor="foo")
    with pytest.raises(ParameterError, match=rf"shape_tensor = 'foo'; valid values are {SHAPES}"):
        RunConfig(shape_tensor="foo")
    with pytest.raises(ParameterError, match="unknown shape tensor 'foo'"):
        vf.shape_tensors(_tissue(), "foo")
    code, _, err = run_cli(capsys, "run", "--out", tmp_path / "x.h5", "--cells", "100",
                           "--shape-tensor", "foo", "--quiet")
    assert code == 2 and "--shape-tensor: invalid choice: 'foo'" in err
    assert all(name in err for name in SHAPES.split(", "))


# --------------------------------------------------------------------------- invalid input mesh
def test_simulation_refuses_a_mesh_with_a_corrupt_twin():
    t = _tissue()
    t.he_twin[0] = t.he_twin[2]
    with pytest.raises(MeshError, match=r"half-edge \d+: twin"):
        Simulation(t, vf.VertexModel(beta=0.3))


def test_simulation_refuses_a_mesh_with_a_non_finite_position():
    t = _tissue()
    t.positions[5] = np.nan
    with pytest.raises(MeshError, match=r"vertex 5 has a non-finite position"):
        Simulation(t, vf.VertexModel(beta=0.3))


def test_simulation_refuses_a_mesh_with_a_broken_next_cycle():
    t = _tissue()
    t.he_next[0] = t.he_next[t.he_next[0]]
    with pytest.raises(MeshError):
        Simulation(t, vf.VertexModel(beta=0.3))


# --------------------------------------------------------------------------- blow-up
@pytest.fixture
def unstable(monkeypatch):
    monkeypatch.setattr(defaults, "MAX_STABLE_DT", 10.0)


def _check_blow_up(exc: SimulationError, sim: Simulation):
    assert isinstance(exc, VertexflowError)
    assert isinstance(exc.step, int) and isinstance(exc.cell, int)
    assert 0 < exc.step <= sim.step + 1
    assert 0 <= exc.cell < sim.tissue.n_cells
    message = str(exc)
    assert f"step {exc.step}" in message
    assert f"cell {exc.cell}" in message
    assert "dt" in message
    area = vf.cell_areas(sim.tissue)[exc.cell]
    assert not area > 0, f"the reported cell {exc.cell} has area {area} > 0"


def test_blow_up_raises_simulation_error_naming_step_and_cell(unstable):
    sim = Simulation(_tissue(), vf.VertexModel(beta=0.3), dt=0.5)
    with pytest.raises(SimulationError, match=r"blew up at step \d+ .*cell \d+") as info:
        sim.run(100)
    _check_blow_up(info.value, sim)


@pytest.mark.parametrize("dt, record_every", [(0.5, 1), (0.35, 1), (0.35, 2)])
def test_blow_up_keeps_the_records_before_it(unstable, tmp_path, dt, record_every):
    t = _tissue()
    model = vf.VertexModel(beta=0.3)
    sim = Simulation(t, model, dt=dt, record_every=record_every)
    path = tmp_path / "blow.h5"
    with TrajectoryWriter.create(path, t, model, {"dt": dt}, 1, record_every) as writer:
        with pytest.raises(SimulationError) as info:
            sim.run(1000, writers=[writer])
    exc = info.value
    _check_blow_up(exc, sim)
    with open_trajectory(path) as traj:
        obs = traj.observables
        np.testing.assert_array_equal(obs["step"], np.arange(0, exc.step, record_every))
        for name, values in obs.items():
            assert values.shape[0] == obs["step"].shape[0], name
            assert np.all(np.isfinite(values)), name
        np.testing.assert_array_equal(traj.frame_steps, obs["step"])
        traj.frame(-1).validate()
        log = traj.t1_log
        assert np.all(log.step < exc.step)


def test_blow_up_on_the_command_line(unstable, tmp_path, capsys):
    path = tmp_path / "blow.h5"
    code, out, err = run_cli(capsys, "run", "--out", path, "--init", "voronoi", "--cells", "100",
                             "--dt", "0.5", "--no-prepare", "--steps", "100", "--record-every",
                             "1", "--frame-every", "1", "--seed", "1", "--quiet")
    assert code == 2
    assert "blew up at step" in err and "cell" in err and "Traceback" not in err
    with open_trajectory(path) as traj:
        steps = traj.observables["step"]
        assert len(steps) >= 1 and steps[0] == 0
        traj.frame(-1).validate()
    code, out, err = run_cli(capsys, "info", path, "--json")
    assert code == 0, err


# --------------------------------------------------------------------------- corrupt files
def test_missing_file():
    with pytest.raises(TrajectoryError, match="no trajectory file"):
        open_trajectory("/nonexistent/run.h5")


def test_random_bytes(tmp_path, capsys):
    path = tmp_path / "random.h5"
    path.write_bytes(np.random.default_rng(0).bytes(5000))
    with pytest.raises(TrajectoryError, match=r"is not an HDF5 file, so not a vertexflow"):
        open_trajectory(path)
    code, _, err = run_cli(capsys, "info", path)
    assert code == 2 and "not an HDF5 file" in err and "Traceback" not in err


def test_plain_hdf5_without_format(tmp_path, capsys):
    path = tmp_path / "plain.h5"
    with h5py.File(path, "w") as f:
        f["data"] = np.arange(10)
    with pytest.raises(TrajectoryError, match="not a vertexflow trajectory"):
        open_trajectory(path)
    code, _, err = run_cli(capsys, "info", path, "--json")
    assert code == 2 and "not a vertexflow trajectory" in err


def test_wrong_schema_version(tmp_path, trajectory_file):
    path = tmp_path / "v99.h5"
    path.write_bytes(trajectory_file.read_bytes())
    with h5py.File(path, "r+") as f:
        f.attrs["schema_version"] = 99
    with pytest.raises(TrajectoryError, match="schema version 99"):
        open_trajectory(path)


def test_missing_group(tmp_path, trajectory_file):
    path = tmp_path / "nogroup.h5"
    path.write_bytes(trajectory_file.read_bytes())
    with h5py.File(path, "r+") as f:
        del f["observables"]
    with pytest.raises(TrajectoryError, match="lacks the group /observables"):
        open_trajectory(path)


def test_corrupt_metadata(tmp_path, trajectory_file, capsys):
    path = tmp_path / "badjson.h5"
    path.write_bytes(trajectory_file.read_bytes())
    with h5py.File(path, "r+") as f:
        f.attrs["params"] = "{not json"
    with pytest.raises(TrajectoryError, match="damaged metadata"):
        open_trajectory(path)
    code, _, err = run_cli(capsys, "info", path)
    assert code == 2 and "damaged metadata" in err


def test_a_writer_closed_before_its_first_frame_leaves_no_file(tmp_path, capsys):
    """Defect 5 of issue 9: no stub that blocks a rerun."""
    t = _tissue()
    path = tmp_path / "empty.h5"
    TrajectoryWriter.create(path, t, vf.VertexModel(beta=0.0), {}, 1, 10).close()
    assert list(tmp_path.iterdir()) == []
    code, _, err = run_cli(capsys, "info", path)
    assert code == 2 and "no trajectory file" in err


# A truncated file is read in a subprocess: a reader that hangs on it must fail this test,
# not stall the suite.
_READ_TRUNCATED = textwrap.dedent("""
    import sys
    from vertexflow.errors import TrajectoryError
    from vertexflow.io.trajectory import open_trajectory
    try:
        with open_trajectory(sys.argv[1]) as traj:
            traj.observables, traj.t1_log, traj.frame(-1), traj.last_observables()
    except TrajectoryError as exc:
        print("TrajectoryError:", exc)
        sys.exit(0)
    print("read without error")
    sys.exit(1)
""")
TIMEOUT = 15


@pytest.fixture
def truncated(tmp_path, trajectory_file):
    data = trajectory_file.read_bytes()
    path = tmp_path / "truncated.h5"
    path.write_bytes(data[: len(data) // 2])
    return path


def _run(argv):
    """The completed process, or None if it ran longer than TIMEOUT seconds."""
    try:
        return subprocess.run(argv, capture_output=True, text=True, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return None


def test_truncated_file_open_trajectory(truncated):
    r = _run([sys.executable, "-c", _READ_TRUNCATED, str(truncated)])
    if r is None:
        pytest.fail(f"open_trajectory on a truncated file hung for more than {TIMEOUT} s")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "TrajectoryError:" in r.stdout and str(truncated) in r.stdout
    assert "truncated" in r.stdout or "corrupt" in r.stdout


def test_truncated_file_info(truncated):
    r = _run([sys.executable, "-m", "vertexflow.cli", "info", str(truncated)])
    if r is None:
        pytest.fail(f"`vertexflow info` on a truncated file hung for more than {TIMEOUT} s")
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.startswith("vertexflow: error:") and "Traceback" not in r.stderr
    assert "truncated" in r.stderr or "corrupt" in r.stderr


def test_blow_up_in_a_box_too_small_for_the_cells_names_the_box():
    """The 2 x 2 periodic honeycomb at beta = 0.315: its cells elongate until an edge spans
    half the box, where the minimum image (through which edges are measured) jumps."""
    t = vf.four_cell_periodic(noise=0.01, seed=1)
    sim = Simulation(t, vf.VertexModel(beta=0.315))
    with pytest.raises(SimulationError, match="half the periodic box") as info:
        sim.run(200_000)
    assert "more cells" in str(info.value) and "--dt" not in str(info.value)
    box = sim.tissue.box
    assert min(box.Lx, box.Ly) < 8
