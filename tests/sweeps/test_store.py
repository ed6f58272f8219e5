"""A sweep's records and its Dataset: steady-state means, means and standard errors over
seeds, failed and pending points, the netCDF file and its resume checks."""

import math
import tomllib

import numpy as np
import pytest
import xarray as xr

from vertexflow.analysis import Observable, register, unregister
from vertexflow.errors import ParameterError
from vertexflow.sweeps import PointStore, Sweep, open_results, result_names, steady_names, steady_state
from vertexflow.sweeps.store import DONE, FAILED

TEXT = ("[run]\ncells = 20\n[grid]\nbeta = [0.1, 0.2]\nseed = [1, 2, 3]\n"
        "[measure]\nshear_modulus = true\n")


def make_sweep(text=TEXT) -> Sweep:
    return Sweep.from_dict(tomllib.loads(text), text)


def test_the_steady_state_names_are_the_observable_table():
    names = steady_names()
    for name in ("q", "psi6", "Z", "k_T1", "energy", "sigma_xy", "mean_area", "mean_perimeter"):
        assert name in names
    for control in ("step", "time", "strain", "beta", "n_T1", "stress"):
        assert control not in names
    register(Observable("tension_test", lambda s: 0.0, "f8", "1", "a test observable"))
    try:
        assert "tension_test" in steady_names()
    finally:
        unregister("tension_test")
    assert result_names(make_sweep().measure)[-2:] == ("G_xy", "G_xy_err")


def test_steady_state_averages_the_last_window_like_numpy():
    rng = np.random.default_rng(0)
    n = 50
    series = {name: rng.random(n) for name in steady_names() if not name.startswith("sigma_")}
    series["time"] = np.arange(n) * 0.2
    series["stress"] = rng.random((n, 2, 2))
    out = steady_state(series, window=2.0)  # times 7.8 ... 9.8: the last 11 records
    assert out["q"] == pytest.approx(series["q"][-11:].mean(), rel=1e-15)
    assert out["sigma_xy"] == pytest.approx(series["stress"][-11:, 0, 1].mean(), rel=1e-15)
    assert out["sigma_yy"] == pytest.approx(series["stress"][-11:, 1, 1].mean(), rel=1e-15)
    assert steady_state(series, window=0.0)["Z"] == series["Z"][-1]


def test_the_dataset_holds_values_means_errors_failures(tmp_path):
    store = PointStore(tmp_path / "s", make_sweep()).open()
    rng = np.random.default_rng(1)
    stored = {}
    for point in store.sweep.points():
        if point == {"beta": 0.2, "seed": 3}:
            store.save(point, FAILED, error="SimulationError: the run blew up")
        elif point != {"beta": 0.2, "seed": 2}:  # left pending
            results = {name: float(rng.random()) for name in result_names(store.sweep.measure)}
            stored[(point["beta"], point["seed"])] = results
            store.save(point, DONE, results)
    ds = xr.open_dataset(store.write_dataset(), engine="h5netcdf").load()
    assert ds["q"].dims == ("beta", "seed") and list(ds["seed"].values) == [1, 2, 3]
    assert ds["q"].sel(beta=0.1, seed=2) == stored[(0.1, 2)]["q"]
    assert list(ds["status"].sel(beta=0.2).values) == ["done", "pending", "failed"]
    assert ds["error"].sel(beta=0.2, seed=3) == "SimulationError: the run blew up"
    assert math.isnan(ds["G_xy"].sel(beta=0.2, seed=3))
    q01 = np.array([stored[(0.1, s)]["q"] for s in (1, 2, 3)])
    assert float(ds["q_mean"].sel(beta=0.1)) == pytest.approx(q01.mean())
    assert float(ds["q_sem"].sel(beta=0.1)) == pytest.approx(q01.std(ddof=1) / np.sqrt(3))
    assert float(ds["q_mean"].sel(beta=0.2)) == stored[(0.2, 1)]["q"]  # one seed: no error
    assert math.isnan(ds["q_sem"].sel(beta=0.2))
    assert ds.attrs["sweep"] == TEXT and ds.attrs["n_done"] == 4 and ds.attrs["n_failed"] == 1
    assert "vertexflow_version" in ds.attrs
    xr.testing.assert_identical(ds, open_results(store.folder))
    assert [p for p in store.todo()] == [{"beta": 0.2, "seed": 2}, {"beta": 0.2, "seed": 3}]


def test_a_folder_of_another_sweep_is_refused(tmp_path):
    PointStore(tmp_path, make_sweep()).open()
    PointStore(tmp_path, make_sweep(TEXT.replace("[0.1, 0.2]", "[0.1, 0.3]"))).open()  # grid grows
    with pytest.raises(ParameterError, match="other \\[run\\] or \\[measure\\].*another --out"):
        PointStore(tmp_path, make_sweep(TEXT.replace("cells = 20", "cells = 30"))).open()
    with pytest.raises(ParameterError, match="run `vertexflow sweep"):
        open_results(tmp_path / "nothing")
