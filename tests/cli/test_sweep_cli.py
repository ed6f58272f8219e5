"""`vertexflow sweep`, `phase-diagram` and `curves`: errors in one line (exit 2), and the
figures from hand-made results."""

import pytest

from vertexflow.sweeps import PointStore, Sweep, result_names
from vertexflow.sweeps.store import DONE

from conftest import run_cli


@pytest.mark.parametrize("text, message", [
    ("[run]\nseed = 1\n[grid]\nbetta = [0.1]\n", "unknown parameter 'betta' in [grid]"),
    ("[run]\nseed = 1\n[grid]\ncells = [-1]\n", "grid key cells = -1 is invalid"),
    ("[grid]\nbeta = [0.1]\n", "no seed"),
])
def test_bad_sweep_files_exit_2_in_one_line(tmp_path, capsys, text, message):
    (tmp_path / "s.toml").write_text(text)
    code, out, err = run_cli(capsys, "sweep", tmp_path / "s.toml", "--out", tmp_path / "out")
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()  # refused before anything ran


def test_missing_inputs_exit_2(tmp_path, capsys):
    code, _, err = run_cli(capsys, "sweep", tmp_path / "none.toml", "--out", tmp_path / "o")
    assert code == 2 and "cannot read the sweep file" in err
    code, _, err = run_cli(capsys, "phase-diagram", tmp_path, "-o", tmp_path / "f.png")
    assert code == 2 and "run `vertexflow sweep" in err
    (tmp_path / "s.toml").write_text("[run]\nseed = 1\n[grid]\nbeta = [0.1]\n")
    code, _, err = run_cli(capsys, "sweep", tmp_path / "s.toml", "--out", tmp_path / "o",
                           "--workers", "0")
    assert code == 2 and "--workers = 0" in err
    code, _, err = run_cli(capsys, "sweep", tmp_path / "s.toml", "--out", tmp_path / "o",
                           "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786")
    assert code == 2 and "drop one of the two" in err
    code, _, err = run_cli(capsys, "sweep", tmp_path / "s.toml", "--out", tmp_path / "o",
                           "--scheduler", "nonsense://", "--quiet")
    assert code == 2 and "cannot reach a Dask scheduler at 'nonsense://'" in err
    assert len(err.strip().splitlines()) == 1
    code, _, err = run_cli(capsys, "curves", tmp_path / "o", "-o", tmp_path / "f.xyz")
    assert code == 2 and "'.xyz' is not an image format" in err
    code, _, err = run_cli(capsys, "curves", tmp_path / "s.toml")
    assert code == 2 and "is not a netCDF file" in err


def fake_results(folder, grid: dict, measure: dict):
    """A sweep folder whose points hold smooth made-up numbers (q grows with beta)."""
    data = {"run": {"cells": 100}, "grid": grid, "measure": measure}
    sweep = Sweep.from_dict(data)
    store = PointStore(folder, sweep).open()
    for point in sweep.points():
        beta = point["beta"]
        values = {name: 0.01 for name in result_names(sweep.measure)}
        values.update(q=2 * max(0.0, beta - 0.2), Z=3 + max(0.0, beta - 0.25),
                      k_T1=1e-3 * (beta > 0.37), psi6=1 - beta, G_xy=0.05 - 0.25 * beta)
        store.save(point, DONE, values)
    store.write_dataset()
    return sweep


def test_phase_diagram_and_curves_draw_pngs(tmp_path, capsys):
    beta = {"start": 0.0, "stop": 0.6, "step": 0.1}
    fake_results(tmp_path / "fig2", {"beta": beta, "P0": [1.0, 2.0, 3.0], "seed": [1]},
                 {"shear_modulus": True})
    code, out, err = run_cli(capsys, "phase-diagram", tmp_path / "fig2", "-o", tmp_path / "f2.png")
    assert code == 0 and not err and (tmp_path / "f2.png").read_bytes()[:4] == b"\x89PNG"
    fake_results(tmp_path / "fig1", {"init": ["hexagonal", "voronoi"], "beta": beta,
                                     "seed": [1, 2]}, {"shear_modulus": True})
    code, out, err = run_cli(capsys, "curves", tmp_path / "fig1", "-o", tmp_path / "f1.png")
    assert code == 0 and (tmp_path / "f1.png").stat().st_size > 1000
    code, _, err = run_cli(capsys, "phase-diagram", tmp_path / "fig1", "-o", tmp_path / "x.png")
    assert code == 2 and "init" in err and "separate folders" in err
