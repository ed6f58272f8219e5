"""One-line errors, limits and truthful messages (issue 9, defects 8, 9, 12, 14-16 and
"What a new user trips over")."""

import json

import pytest

import vertexflow as vf
from vertexflow.cli import main
from vertexflow.io import open_trajectory

from conftest import run_cli

SMALL = ["--cells", "100", "--seed", "1", "--quiet"]


@pytest.fixture(scope="module")
def ramp_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("ramp") / "ramp.h5"
    assert main(["activity-ramp", "--out", str(path), "--beta-start", "0.1", "--beta-end",
                 "0.13", "--dbeta", "0.01", "--t-relax", "1", *SMALL]) == 0
    return path


@pytest.mark.parametrize("argv, message", [
    (["run", "--steps", str(2**63)], "steps = 9223372036854775808 is too large"),
    (["run", "--seed", "18446744073709551616"], "seeds are stored as 64-bit integers"),
    (["run", "--t1-new-length", "100"], "half the box"),
    (["run", "--t1-threshold", "1e300"], "half the box"),
    (["shear", "ramp", "--strain-step", "1e-12"], "use a larger --strain-step"),
    (["shear", "ramp", "--strain-step", "0"], "--strain-step = 0.0"),
    (["shear", "ramp", "--strain-step", "nan"], "--strain-step = nan"),
    (["shear", "ramp", "--max-strain", "inf"], "--max-strain = inf"),
    (["activity-ramp", "--dbeta", "1e-12"], "use a larger --dbeta"),
    (["activity-ramp", "--t-relax", "nan"], "--t-relax = nan"),
    (["run", "--out", "/dev/null", "--overwrite"], "not a regular file"),
    (["run", "--dt", "1e-12"], "--no-prepare"),
])
def test_bad_parameters_are_refused_at_once_in_one_line(tmp_path, capsys, argv, message):
    if "--out" not in argv:
        argv = [*argv, "--out", str(tmp_path / "x.h5")]
    code, _, err = run_cli(capsys, *argv, "--cells", "100", "--quiet")
    assert code == 2 and message in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize("argv, message", [
    (["-o", "a.xyz"], "not an image format"), (["--dpi", "0"], "--dpi = 0"),
])
def test_plot_options_are_checked(tmp_path, capsys, ramp_file, argv, message):
    code, _, err = run_cli(capsys, "plot", ramp_file, *argv)
    assert code == 2 and message in err


def test_plot_without_extension_says_what_it_wrote(tmp_path, capsys, ramp_file):
    code, out, _ = run_cli(capsys, "plot", ramp_file, "-o", tmp_path / "noext")
    assert code == 0 and f"wrote {tmp_path / 'noext.png'}" in out
    assert (tmp_path / "noext.png").exists()


def test_movie_size_is_limited(tmp_path, capsys, ramp_file):
    code, _, err = run_cli(capsys, "movie", ramp_file, "--size", "20000", "-o",
                           tmp_path / "m.mp4")
    assert code == 2 and "at most 4096" in err


def test_shearing_a_ramp_uses_the_beta_of_its_last_frame(tmp_path, ramp_file):
    """Defect 8: the model in force at each frame is recovered from the file."""
    from vertexflow.runner import shear_source

    _, config, _ = shear_source(ramp_file)
    with open_trajectory(ramp_file) as traj:
        assert traj.model.beta == pytest.approx(0.1)
        assert config.beta == pytest.approx(0.13) == traj.observables["beta"][-1]


def test_resume_of_a_protocol_refuses_changed_options(tmp_path, capsys, ramp_file):
    """Defect 9."""
    code, _, err = run_cli(capsys, "activity-ramp", "--out", ramp_file, "--resume",
                           "--beta-end", "0.4", "--quiet")
    assert code == 2 and "beta_end = 0.13" in err and "drop --beta-end" in err
    assert "damaged" not in err
    code, _, err = run_cli(capsys, "activity-ramp", "--out", ramp_file, "--resume",
                           "--beta-end", "0.13", "--quiet")
    assert code == 0, err
    path = tmp_path / "shear.h5"
    assert main(["shear", "ramp", "--out", str(path), "--steps", "0", "--max-strain", "0.02",
                 "--relax", "1", *SMALL]) == 0
    code, _, err = run_cli(capsys, "shear", "ramp", "--out", path, "--resume",
                           "--max-strain", "0.5", "--quiet")
    assert code == 2 and "max_strain = 0.02" in err and "damaged" not in err
    code, _, err = run_cli(capsys, "run", "--out", path, "--resume", "--quiet")
    assert code == 2 and "holds shear_ramp, not a plain run" in err and "damaged" not in err


def test_run_returns_the_observables_of_the_final_state():
    """Defect 16."""
    sim = vf.Simulation(vf.hexagonal(36, seed=1), vf.VertexModel(), record_every=100)
    assert sim.run(150)["step"] == 150


def test_quick_start_twice_hints_at_overwrite(tmp_path, capsys):
    path = tmp_path / "run.h5"
    assert main(["run", "--out", str(path), "--steps", "10", *SMALL]) == 0
    code, _, err = run_cli(capsys, "run", "--out", path, "--steps", "10", *SMALL)
    assert code == 2 and "--overwrite" in err and "--resume" in err


def test_no_arguments_lists_every_command(capsys):
    code, _, err = run_cli(capsys)
    assert code == 2
    for command in ("run", "info", "shear", "plot", "movie", "export", "activity-ramp"):
        assert command in err


def test_every_option_has_help(capsys):
    from vertexflow.cli import build_parser

    for name, sub in build_parser().subcommands.items():
        for action in sub._actions:
            assert action.help, f"{name} {action.option_strings or action.dest} has no help"


def test_info_shows_the_protocol_beta_and_strict_json(capsys, ramp_file):
    code, out, _ = run_cli(capsys, "info", ramp_file)
    assert code == 0 and "protocol activity_ramp" in out and "t1_new_length   0.015" in out
    assert "beta            0.13" in out
    code, out, _ = run_cli(capsys, "info", ramp_file, "--json")
    data = json.loads(out, parse_constant=lambda c: pytest.fail(f"{c} is not JSON"))
    assert data["protocol"]["kind"] == "activity_ramp"


def test_a_ramp_that_never_peaks_does_not_report_a_yield_stress(tmp_path, capsys):
    code, out, _ = run_cli(capsys, "shear", "ramp", "--out", tmp_path / "r.h5", "--steps",
                           "0", "--max-strain", "0.03", "--relax", "1", "--init", "hexagonal",
                           "--beta", "0", *SMALL)
    assert code == 0 and "no yield up to strain 0.03" in out
