"""Sweep files: grid keys are RunConfig's, ranges include their stop, bad values are
refused before anything runs, invalid combinations only mark their points."""

import tomllib

import pytest

from vertexflow.config import RunConfig
from vertexflow.errors import ParameterError
from vertexflow.sweeps import Measure, Sweep, load_sweep


def sweep(text: str) -> Sweep:
    return Sweep.from_dict(tomllib.loads(text), text)


def test_a_range_includes_its_stop_and_rounds_its_values():
    s = sweep("[run]\nseed = 1\n[grid]\nbeta = {start = 0.0, stop = 0.6, step = 0.05}\n"
              "cells = {start = 12, stop = 20, step = 4}\n")
    assert s.grid["beta"] == tuple(round(0.05 * k, 12) for k in range(13))
    assert s.grid["beta"][6] == 0.3 and s.grid["beta"][-1] == 0.6
    assert s.grid["cells"] == (12, 16, 20) and all(isinstance(c, int) for c in s.grid["cells"])
    assert s.shape == (13, 3) and s.n_points == 39


def test_points_are_the_grid_in_c_order_with_run_values():
    s = sweep("[run]\ncells = 20\n[grid]\nbeta = [0.1, 0.2]\nseed = [1, 2, 3]\n")
    points = list(s.points())
    assert points[:2] == [{"beta": 0.1, "seed": 1}, {"beta": 0.1, "seed": 2}]
    assert len(points) == 6
    assert s.config(points[-1]) == RunConfig(cells=20, beta=0.2, seed=3)


def test_every_runconfig_key_is_a_grid_key_and_others_are_refused():
    values = {**RunConfig().to_dict(), "cells": 20, "frame_every": 1000, "t1_new_length": 0.02}
    for key in RunConfig.keys():
        if key != "seed":
            s = Sweep.from_dict({"run": {"seed": 1}, "grid": {key: [values[key]]}})
            assert s.config(next(s.points())) == RunConfig(seed=1, **{key: values[key]})
    with pytest.raises(ParameterError, match=r"'betta'.*valid ones are: init, cells"):
        sweep("[run]\nseed = 1\n[grid]\nbetta = [0.1]\n")
    with pytest.raises(ParameterError, match=r"'stepz'.*\[run\]"):
        sweep("[run]\nstepz = 1\nseed = 1\n[grid]\nbeta = [0.1]\n")
    s = sweep("[run]\nseed = 1\n[grid]\nt1-rule = ['fixed', 'lengthening']\nkp = [0.02]\n")
    assert list(s.grid) == ["t1_rule", "K_P"]  # dashes and legacy keys as RunConfig reads them


@pytest.mark.parametrize("text, message", [
    ("[run]\nseed = 1\n[grid]\ncells = [20, -1]\n", r"grid key cells = -1 is invalid at every point: cells = -1"),
    ("[run]\nseed = 1\n[grid]\ninit = ['hexagonal', 'square']\n", r"init = 'square'.*valid"),
    ("[run]\nseed = 1\n[grid]\nbeta = []\n", "non-empty list"),
    ("[run]\nseed = 1\n[grid]\nbeta = [0.1, 0.1]\n", "repeats a value"),
    ("[run]\nseed = 1\n[grid]\nbeta = {start = 0.5, stop = 0.1, step = 0.1}\n", "below start"),
    ("[run]\nseed = 1\n[grid]\nbeta = {start = 0, stop = 1}\n", "a range is"),
    ("[run]\nseed = 1\n[grid]\nbeta = [0.1]\n[measure]\nwindows = 3\n", r"'windows' in \[measure\]"),
    ("[run]\nseed = 1\n[grid]\nbeta = [0.1]\n[measure]\nshear_modulus = 1\n", "true or false"),
    ("[run]\nbeta = 0.1\nseed = 1\n[grid]\nbeta = [0.1]\n", "both in"),
    ("[grid]\nbeta = [0.1]\n", "no seed"),
    ("[run]\nseed = 1\n", r"\[grid\] table.*missing"),
    ("[run]\nseed = 1\n[grid]\nbeta = [0.1]\n[measures]\n", r"unknown table 'measures'"),
    ("run = 3\n[grid]\nbeta = [0.1]\n", r"run = 3 is not a table"),
])
def test_bad_sweeps_are_refused_naming_the_problem(text, message):
    with pytest.raises(ParameterError, match=message):
        sweep(text)


def test_a_combination_invalid_only_together_is_not_refused():
    s = sweep("[run]\nseed = 1\nsteps = 100\n[grid]\nrecord_every = [10, 20]\n"
              "frame_every = [30, 40]\n")
    with pytest.raises(ParameterError, match="multiple of record_every"):
        s.config({"record_every": 20, "frame_every": 30})
    assert s.config({"record_every": 20, "frame_every": 40}).frame_every == 40


def test_load_sweep_reads_files_and_reports_bad_ones(tmp_path):
    good = tmp_path / "s.toml"
    good.write_text("[run]\nseed = 1\n[grid]\nbeta = [0.1]\n")
    assert load_sweep(good).text == good.read_text()
    (tmp_path / "bad.toml").write_text("[grid\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_sweep(tmp_path / "bad.toml")
    with pytest.raises(ParameterError, match="cannot read the sweep file"):
        load_sweep(tmp_path / "missing.toml")


def test_measure_defaults_come_from_defaults():
    from vertexflow import defaults

    m = Measure()
    assert (m.window, m.relax, m.strain) == (defaults.SWEEP_WINDOW, defaults.SHEAR_RELAX,
                                             defaults.SHEAR_STRAIN)
    assert not m.shear_modulus and not m.yield_stress


def test_a_sweep_made_in_python_carries_its_toml():
    s = Sweep.from_dict({"run": {"cells": 20, "init": "voronoi", "prepare": False, "dt": 1e-3},
                         "grid": {"beta": {"start": 0.1, "stop": 0.3, "step": 0.1},
                                  "seed": [1, 2]},
                         "measure": {"shear_modulus": True, "relax": 50.0}})
    again = sweep(s.text)
    assert (again.run, again.grid, again.measure) == (s.run, s.grid, s.measure)
    assert again.grid["beta"] == (0.1, 0.2, 0.3)
