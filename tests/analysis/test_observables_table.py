"""The table of recorded observables: one entry is all it takes to record, store, show
and plot a new observable."""

import h5py
import numpy as np
import pytest

import vertexflow as vf
from vertexflow.analysis import OBSERVABLES, Observable, register, unregister
from vertexflow.config import RunConfig

from conftest import quiet_run, run_cli


@pytest.fixture
def max_area():
    """An observable registered for one test: the largest cell area."""
    entry = register(Observable("max_area", lambda s: s.geometry.area.max(), "f8", "A0",
                                "largest cell area", label="max area"))
    yield entry
    unregister("max_area")


def test_a_registered_observable_is_recorded_stored_shown_and_plotted(max_area, tmp_path,
                                                                       capsys):
    path = tmp_path / "extra.h5"
    result = quiet_run(RunConfig(cells=100, steps=200, seed=1, record_every=100, frame_every=100),
                       path)
    with vf.open_trajectory(path) as traj:
        last_frame = traj.frame(-1)
    assert result.observables["max_area"] == pytest.approx(vf.cell_areas(last_frame).max(),
                                                          rel=1e-12)
    with h5py.File(path, "r") as f:
        series = f["observables/max_area"]
        assert series.shape == (3,) and series.dtype == np.float64
    with vf.open_trajectory(path) as traj:
        assert "max_area" in traj.observables
        assert traj.last_observables()["max_area"] == result.observables["max_area"]
    code, out, err = run_cli(capsys, "info", path)
    assert code == 0, err
    assert any(line.split()[:1] == ["max_area"] for line in out.splitlines())
    from vertexflow.plot.series import panels

    assert max_area in panels()
    assert "`max_area`" in vf.analysis.observables.markdown_table()


def test_files_written_before_a_registration_still_read(max_area, tmp_path):
    unregister("max_area")
    try:
        path = tmp_path / "old.h5"
        quiet_run(RunConfig(cells=100, steps=100, seed=1, record_every=100), path)
    finally:
        register(max_area)
    with vf.open_trajectory(path) as traj:
        assert "max_area" not in traj.observables and "q" in traj.observables
    with pytest.raises(vf.TrajectoryError, match="max_area"):
        vf.runner.resume_run(path, steps=200)


def test_table_entries_are_well_formed():
    assert list(OBSERVABLES)[:2] == ["step", "time"]
    for entry in OBSERVABLES.values():
        assert entry.dtype in ("f8", "i8") and entry.unit and entry.description
    with pytest.raises(vf.ParameterError, match="already registered"):
        register(OBSERVABLES["q"])
    with pytest.raises(vf.ParameterError, match="dtype"):
        Observable("bad", lambda s: 0, "f4", "1", "a bad dtype")


def test_measured_observables_read_as_items_and_attributes():
    sim = vf.Simulation(vf.hexagonal(100, seed=1), vf.VertexModel(beta=0.0), record_every=10)
    obs = sim.run(10)
    assert obs.q == obs["q"] and set(obs) == set(OBSERVABLES)
    with pytest.raises(AttributeError, match="no observable"):
        obs.not_there
