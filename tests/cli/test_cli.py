"""The command line: `vertexflow run` (options, --config, --resume, --overwrite) and
`vertexflow info` (text and --json).  main(argv) is called in-process."""

import json

import numpy as np
import pytest

from vertexflow.cli import main
from vertexflow.config import RunConfig
from vertexflow.io.trajectory import open_trajectory

from conftest import run_cli

SMALL = ["--cells", "100", "--steps", "500", "--seed", "1", "--quiet"]
INFO_KEYS = ("step", "time", "q", "psi6", "Z", "k_T1", "n_T1", "energy", "stress", "mean_area",
             "mean_perimeter")


@pytest.fixture(scope="module")
def small_file(tmp_path_factory):
    """The file of `vertexflow run --out f.h5 --cells 100 --steps 500 --seed 1 --quiet`."""
    path = tmp_path_factory.mktemp("cli") / "f.h5"
    assert main(["run", "--out", str(path), *SMALL]) == 0
    return path


# --------------------------------------------------------------------------- run
def test_run_exits_0_and_prints_the_output_path(tmp_path, capsys):
    path = tmp_path / "f.h5"
    code, out, err = run_cli(capsys, "run", "--out", path, *SMALL)
    assert code == 0, err
    assert str(path) in out
    assert "done: step 500" in out
    with open_trajectory(path) as traj:
        assert traj.params["cells"] == 100 and traj.params["steps"] == 500
        assert traj.params["seed"] == 1 and traj.seed == 1
        assert traj.observables["step"][-1] == 500
    assert "simulating" not in err  # --quiet: no progress bar


def test_run_is_reproducible_with_a_seed(tmp_path, capsys, small_file):
    path = tmp_path / "again.h5"
    assert run_cli(capsys, "run", "--out", path, *SMALL)[0] == 0
    with open_trajectory(small_file) as a, open_trajectory(path) as b:
        for name, values in a.observables.items():
            np.testing.assert_array_equal(values, b.observables[name], err_msg=name)


def test_run_without_seed_stores_the_drawn_seed(tmp_path, capsys):
    path = tmp_path / "noseed.h5"
    assert run_cli(capsys, "run", "--out", path, "--cells", "100", "--steps", "100", "--quiet")[0] == 0
    with open_trajectory(path) as traj:
        assert isinstance(traj.params["seed"], int) and traj.params["seed"] == traj.seed


# --------------------------------------------------------------------------- info
def test_info_json_is_one_object_with_observables_and_params(small_file, capsys):
    code, out, err = run_cli(capsys, "info", small_file, "--json")
    assert code == 0, err
    data = json.loads(out)  # the whole output is one JSON document
    assert isinstance(data, dict)
    for key in INFO_KEYS:
        assert key in data, key
    assert data["step"] == 500 and isinstance(data["step"], int)
    assert data["time"] == pytest.approx(5.0)
    assert isinstance(data["n_T1"], int)
    stress = np.asarray(data["stress"], dtype=float)
    assert stress.shape == (2, 2)
    assert set(RunConfig.keys()) <= set(data["params"])
    assert data["params"]["cells"] == 100 and data["params"]["seed"] == 1
    with open_trajectory(small_file) as traj:
        last = traj.last_observables()
    for key in INFO_KEYS:
        assert data[key] == last[key], key


def test_info_text_prints_params_and_observables(small_file, capsys):
    code, out, err = run_cli(capsys, "info", small_file)
    assert code == 0, err
    assert "parameters" in out and "observables" in out
    lines = {line.split()[0]: line.split()[1:] for line in out.splitlines()
             if line.startswith("  ") and line.split()}
    for key in RunConfig.keys():
        assert key in lines, f"parameter {key} not printed"
    assert lines["cells"] == ["100"] and lines["seed"] == ["1"] and lines["steps"] == ["500"]
    for key in INFO_KEYS:
        assert key in lines, f"observable {key} not printed"
    assert lines["step"] == ["500"]
    with open_trajectory(small_file) as traj:
        last = traj.last_observables()
    assert float(lines["q"][0]) == pytest.approx(last["q"], rel=1e-5, abs=1e-12)


# --------------------------------------------------------------------------- --config
def test_config_file_is_read_and_the_command_line_overrides_it(tmp_path, capsys):
    toml = tmp_path / "run.toml"
    toml.write_text('[run]\ninit = "hexagonal"\ncells = 100\nsteps = 300\nbeta = 0.25\n'
                    'record-every = 50\nframe_every = 150\nseed = 7\n')
    path = tmp_path / "c.h5"
    code, out, err = run_cli(capsys, "run", "--config", toml, "--out", path, "--beta", "0.35",
                             "--steps", "450", "--quiet")
    assert code == 0, err
    with open_trajectory(path) as traj:
        p = traj.params
        assert p["beta"] == 0.35 and p["steps"] == 450  # command line wins
        assert p["cells"] == 100 and p["record_every"] == 50 and p["frame_every"] == 150
        assert p["seed"] == 7
        assert traj.model.beta == 0.35
        np.testing.assert_array_equal(traj.observables["step"], np.arange(0, 451, 50))
        np.testing.assert_array_equal(traj.frame_steps, [0, 150, 300, 450])


def test_flat_config_file(tmp_path, capsys):
    toml = tmp_path / "flat.toml"
    toml.write_text("cells = 100\nsteps = 200\nseed = 3\nt1-threshold = 0.02\nprepare = false\n")
    path = tmp_path / "flat.h5"
    assert run_cli(capsys, "run", "--config", toml, "--out", path, "--quiet")[0] == 0
    with open_trajectory(path) as traj:
        assert traj.params["t1_threshold"] == 0.02 and traj.params["prepare"] is False
        assert traj.params["steps"] == 200 and traj.preparation == {}


# --------------------------------------------------------------------------- errors
def test_unknown_option_exits_2_and_lists_valid_options(tmp_path, capsys):
    code, out, err = run_cli(capsys, "run", "--out", tmp_path / "x.h5", "--bogus", "3")
    assert code == 2
    assert "--bogus" in err
    assert "valid options" in err
    for option in ("--cells", "--beta", "--steps", "--record-every", "--config", "--resume",
                   "--overwrite"):
        assert option in err, option
    assert not (tmp_path / "x.h5").exists()


def test_misspelt_option_exits_2(tmp_path, capsys):
    code, _, err = run_cli(capsys, "run", "--out", tmp_path / "x.h5", "--cell", "100", "--betta", "1")
    assert code == 2 and "valid options" in err and "--cells" in err


def test_unknown_toml_key_exits_2_and_lists_valid_keys(tmp_path, capsys):
    toml = tmp_path / "bad.toml"
    toml.write_text("cells = 100\nbogus_key = 1\n")
    code, out, err = run_cli(capsys, "run", "--config", toml, "--out", tmp_path / "x.h5", "--quiet")
    assert code == 2
    assert "bogus_key" in err and "valid" in err
    for key in RunConfig.keys():
        assert key in err, key
    assert "Traceback" not in err
    assert not (tmp_path / "x.h5").exists()


def test_invalid_toml_exits_2(tmp_path, capsys):
    toml = tmp_path / "broken.toml"
    toml.write_text("cells = = 100\n")
    code, _, err = run_cli(capsys, "run", "--config", toml, "--out", tmp_path / "x.h5")
    assert code == 2 and "not valid TOML" in err


def test_missing_config_file_exits_2(tmp_path, capsys):
    code, _, err = run_cli(capsys, "run", "--config", tmp_path / "nope.toml", "--out", tmp_path / "x.h5")
    assert code == 2 and "nope.toml" in err


def test_existing_out_without_overwrite_is_refused(tmp_path, capsys, small_file):
    path = tmp_path / "f.h5"
    path.write_bytes(small_file.read_bytes())
    before = path.read_bytes()
    code, out, err = run_cli(capsys, "run", "--out", path, *SMALL)
    assert code == 2
    assert "already exists" in err and str(path) in err
    assert path.read_bytes() == before  # untouched
    code, out, err = run_cli(capsys, "run", "--out", path, *SMALL, "--overwrite")
    assert code == 0, err
    with open_trajectory(path) as traj:
        assert traj.observables["step"][-1] == 500


def test_resume_with_changed_physics_is_refused_and_leaves_the_file_alone(tmp_path, capsys,
                                                                          small_file):
    path = tmp_path / "f.h5"
    path.write_bytes(small_file.read_bytes())
    with open_trajectory(path) as traj:
        params_before = traj.params
        obs_before = traj.observables
        log_before = traj.t1_log
    code, out, err = run_cli(capsys, "run", "--out", path, "--resume", "--steps", "800",
                             "--beta", "0.5", "--quiet")
    assert code == 2
    assert "beta" in err and "0.5" in err and "cannot be changed" in err
    with open_trajectory(path) as traj:
        assert traj.params == params_before, "a refused --resume must not rewrite the parameters"
        for name, values in obs_before.items():
            assert np.array_equal(traj.observables[name], values), \
                f"a refused --resume must not drop records ({name})"
        for name in log_before.FIELDS:
            assert np.array_equal(getattr(traj.t1_log, name), getattr(log_before, name)), name


def test_resume_repeating_the_stored_values_is_accepted(tmp_path, capsys, small_file):
    path = tmp_path / "f.h5"
    path.write_bytes(small_file.read_bytes())
    code, out, err = run_cli(capsys, "run", "--out", path, "--resume", "--steps", "700",
                             "--beta", "0.3", "--cells", "100", "--quiet")
    assert code == 0, err
    assert str(path) in out
    with open_trajectory(path) as traj:
        assert traj.params["steps"] == 700
        np.testing.assert_array_equal(traj.observables["step"], np.arange(0, 701, 100))


def test_resume_of_missing_file_exits_2(tmp_path, capsys):
    code, _, err = run_cli(capsys, "run", "--out", tmp_path / "none.h5", "--resume", "--quiet")
    assert code == 2 and "no trajectory file" in err


def test_info_of_missing_file_exits_2(tmp_path, capsys):
    code, _, err = run_cli(capsys, "info", tmp_path / "none.h5")
    assert code == 2 and "no trajectory file" in err and "Traceback" not in err


def test_no_command_exits_2(capsys):
    code, _, err = run_cli(capsys)
    assert code == 2 and "required" in err and "Traceback" not in err


def test_record_every_alone_sets_a_matching_frame_interval(tmp_path, capsys):
    path = tmp_path / "r.h5"
    code, _, err = run_cli(capsys, "run", "--cells", "100", "--steps", "1000", "--seed", "1",
                           "--record-every", "500", "--out", path, "--quiet")
    assert code == 0, err
    with open_trajectory(path) as traj:
        assert traj.params["frame_every"] == 1000
        assert traj.frame_steps.tolist() == [0, 1000]
        assert traj.observables["step"].tolist() == [0, 500, 1000]


def test_threads_is_checked_first_and_changes_no_result(tmp_path, capsys):
    code, _, err = run_cli(capsys, "run", "--threads", "999", "--out", tmp_path / "x.h5")
    assert code == 2 and err.startswith("vertexflow: error: --threads = 999 but numba has")
    assert "preparation" not in err and not (tmp_path / "x.h5").exists()
    for threads in ("1", "0"):
        assert run_cli(capsys, "run", "--cells", "100", "--steps", "50", "--seed", "2",
                       "--threads", threads, "--out", tmp_path / f"{threads}.h5",
                       "--quiet")[0] == 0
    with open_trajectory(tmp_path / "1.h5") as a, open_trajectory(tmp_path / "0.h5") as b:
        np.testing.assert_array_equal(a.frame(-1).positions, b.frame(-1).positions)
