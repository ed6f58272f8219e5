"""Protocols: the activity ramp of Movie S1, from the runner and the command line."""

import h5py
import numpy as np
import pytest

import vertexflow as vf
from vertexflow import defaults
from vertexflow.config import RunConfig
from vertexflow.runner import resume_activity_ramp, run_activity_ramp

from conftest import run_cli


def _truncate(path, step: int) -> None:
    """Cut a trajectory back to ``step`` as if the run had been killed there."""
    with h5py.File(path, "r+") as f:
        for group in ("frames", "observables"):
            keep = int(np.count_nonzero(f[group]["step"][...] <= step))
            for ds in f[group].values():
                ds.resize(keep, axis=0)


def test_activity_ramp_records_beta_and_resumes(tmp_path):
    config = RunConfig(cells=100, seed=4, record_every=100, frame_every=100)
    full = run_activity_ramp(config, tmp_path / "full.h5", 0.2, 0.24, 0.02, 3.0,
                             progress=False)
    with vf.open_trajectory(full.path) as traj:
        obs = traj.observables
        np.testing.assert_allclose(np.unique(obs["beta"]), [0.2, 0.22, 0.24])
        # beta changes at the start of each relaxation of 300 steps
        np.testing.assert_allclose(obs["beta"][obs["step"] == 300], 0.2)
        np.testing.assert_allclose(obs["beta"][obs["step"] == 400], 0.22)
        assert traj.beta_at(850) == pytest.approx(0.24)
        assert obs["step"][-1] == 900
    short = run_activity_ramp(config, tmp_path / "part.h5", 0.2, 0.24, 0.02, 3.0,
                              progress=False)
    _truncate(short.path, 500)
    resume_activity_ramp(short.path, progress=False)
    with vf.open_trajectory(full.path) as a, vf.open_trajectory(short.path) as b:
        for name in ("step", "beta", "q", "stress"):
            np.testing.assert_array_equal(a.observables[name], b.observables[name])


@pytest.mark.parametrize("command", ["activity-ramp", "ramp"])
def test_activity_ramp_command_and_its_old_name(tmp_path, capsys, command):
    out = tmp_path / f"{command}.h5"
    code, stdout, err = run_cli(capsys, command, "--cells", "100", "--seed", "4",
                                "--beta-start", "0.2", "--beta-end", "0.22", "--dbeta", "0.02",
                                "--t-relax", "1", "--out", out, "--quiet")
    assert code == 0, err
    assert "beta = 0.22 at step 200" in stdout
    with vf.open_trajectory(out) as traj:
        np.testing.assert_allclose(np.unique(traj.observables["beta"]), [0.2, 0.22])


def test_activity_ramp_help_names_the_old_name_as_an_alias(capsys):
    code, out, _ = run_cli(capsys, "--help")
    assert code == 0 and "activity-ramp" in out and "alias kept for one release" in out


# ---------------------------------------------------------------------- shape_ramp
def test_shape_ramp_kick_lets_a_regular_cell_leave_the_unstable_hexagon():
    from vertexflow import theory
    from vertexflow.dynamics import shape_ramp

    def ramp(kick):
        sim = vf.Simulation(vf.single_cell(noise=0.0), vf.VertexModel(beta=0.1),
                            record_every=400_000)
        return shape_ramp(sim, [0.23], 400_000, kick=kick, seed=1)

    assert ramp(0.0).q[0] < 1e-9  # regular to round-off, although beta > beta_1
    kicked = ramp(1e-3)
    assert kicked.q[0] == pytest.approx(theory.single_cell_equilibrium(0.23).q, abs=1e-4)
    assert kicked.beta.tolist() == [0.23] and kicked.edges_per_cell[0] == 6 and kicked.error is None


def test_shape_ramp_refuses_bad_input():
    from vertexflow.dynamics import shape_ramp

    sim = vf.Simulation(vf.single_cell(), vf.VertexModel())
    with pytest.raises(vf.ParameterError, match="kick = -1"):
        shape_ramp(sim, [0.2], 10, kick=-1)
    with pytest.raises(vf.ParameterError, match="expected a 1-D list"):
        shape_ramp(sim, [], 10)


def test_shape_ramp_stops_at_a_blow_up_only_when_asked():
    from vertexflow.dynamics import shape_ramp

    def sim():  # beta = 5 drives A = A0 - beta/2 below zero: the cell inverts
        return vf.Simulation(vf.single_cell(seed=1), vf.VertexModel(), record_every=10_000)

    with pytest.raises(vf.SimulationError, match="inverted"):
        shape_ramp(sim(), [0.1, 5.0], 50_000)
    stopped = shape_ramp(sim(), [0.1, 5.0, 0.1], 50_000, stop_on_blow_up=True)
    assert stopped.beta.tolist() == [0.1] and stopped.error.startswith("beta = 5: the run blew up")


# ------------------------------------------------ activity ramps of the small systems
def _small_ramp(tmp_path, name, **protocol):
    """A short ramp of the free 2 x 2 cluster: t_relax = 3 (300 steps) per plateau."""
    config = RunConfig(init="four", seed=3, record_every=100, frame_every=100)
    return run_activity_ramp(config, tmp_path / name, **{"beta_start": 0.2, "beta_end": 0.3,
                                                          "dbeta": 0.05, "t_relax": 3.0,
                                                          **protocol})


def test_small_system_ramps_take_the_protocol_of_movies_s4_s5(tmp_path):
    config = RunConfig(init="single", seed=2, record_every=10, frame_every=10)
    result = run_activity_ramp(config, tmp_path / "single.h5", t_relax=0.1)
    with vf.open_trajectory(result.path) as traj:
        assert traj.protocol["beta_start"] == defaults.SHAPE_RAMP_BETA_START == 0.1
        assert traj.protocol["dbeta"] == defaults.SHAPE_RAMP_DBETA == 0.004
        assert traj.protocol["kick"] == defaults.SHAPE_RAMP_KICK > 0
        assert traj.observables["beta"][-1] == pytest.approx(0.5)
    sheet = run_activity_ramp(RunConfig(cells=16, seed=2), tmp_path / "sheet.h5", beta_end=0.17)
    with vf.open_trajectory(sheet.path) as traj:
        assert traj.protocol["kick"] == 0.0 and traj.protocol["t_relax"] == defaults.RAMP_T_RELAX


def test_kicked_ramp_resumes_bitwise_and_matches_shape_ramp(tmp_path):
    from vertexflow.dynamics import shape_ramp, shape_ramp_of
    from vertexflow.runner import prepared_tissue, simulation_from_config

    full = _small_ramp(tmp_path, "full.h5", kick=1e-3)
    part = _small_ramp(tmp_path, "part.h5", kick=1e-3)
    _truncate(part.path, 300)  # killed at a plateau's first step
    resume_activity_ramp(part.path, progress=False)
    with vf.open_trajectory(full.path) as a, vf.open_trajectory(part.path) as b:
        np.testing.assert_array_equal(a.frame(-1).positions, b.frame(-1).positions)
        from_file = shape_ramp_of(a)
    # the same ramp in memory: the kick of plateau k drawn from [seed, k] in both
    config = full.config.replace(beta=0.2)
    tissue, _ = prepared_tissue(config)
    in_memory = shape_ramp(simulation_from_config(tissue, config), [0.2, 0.25, 0.3], 300,
                           kick=1e-3, seed=config.seed)
    for name in ("beta", "q", "L_min", "edges_per_cell", "theta_M", "Z", "n_T1"):
        np.testing.assert_allclose(getattr(from_file, name), getattr(in_memory, name),
                                   rtol=1e-12, atol=1e-12, err_msg=name)
    unkicked = _small_ramp(tmp_path, "none.h5", kick=0.0)
    with vf.open_trajectory(unkicked.path) as traj:
        assert not np.array_equal(traj.frame(-1).positions, vf.open_trajectory(full.path).frame(-1).positions)


def test_plot_ramps_draws_several_systems_and_refuses_a_plain_run(tmp_path, capsys):
    ramp = _small_ramp(tmp_path, "four.h5")
    code, out, err = run_cli(capsys, "plot", "--ramps", ramp.path, ramp.path,
                             "-o", tmp_path / "ramps.png")
    assert code == 0, err
    assert (tmp_path / "ramps.png").stat().st_size > 10_000
    plain = tmp_path / "plain.h5"
    assert run_cli(capsys, "run", "--init", "single", "--steps", "10", "--out", plain,
                   "--quiet")[0] == 0
    code, out, err = run_cli(capsys, "plot", "--ramps", plain, "-o", tmp_path / "x.png")
    assert code == 2 and "is not an activity ramp" in err and "vertexflow activity-ramp" in err
    code, out, err = run_cli(capsys, "plot", plain, plain, "-o", tmp_path / "x.png")
    assert code == 2 and "2 files given" in err


def test_small_system_ramp_records_sparsely_unless_told(tmp_path, capsys):
    out = tmp_path / "single.h5"
    code, _, err = run_cli(capsys, "activity-ramp", "--init", "single", "--t-relax", "200",
                           "--beta-start", "0.2", "--beta-end", "0.2", "--out", out, "--quiet")
    assert code == 0, err
    with vf.open_trajectory(out) as traj:  # a plateau of 20000 steps
        assert traj.params["record_every"] == defaults.SHAPE_RAMP_RECORD_EVERY == 10_000
        assert traj.params["frame_every"] == 20_000 and traj.frame_steps.tolist() == [0, 20_000]
    code, _, err = run_cli(capsys, "activity-ramp", "--init", "single", "--t-relax", "200",
                           "--beta-start", "0.2", "--beta-end", "0.2", "--out", out, "--quiet",
                           "--overwrite", "--record-every", "500")
    assert code == 0, err
    with vf.open_trajectory(out) as traj:
        assert traj.params["record_every"] == 500 and traj.n_records == 41
