"""Runs of large tissues (parallel kernels, renumbering) through the runner: a split and
resumed run repeats the uninterrupted one bit for bit, as small runs do."""

import numba
import pytest
from conftest import assert_same_trajectory, quiet_run

from vertexflow import defaults
from vertexflow._kernels import parallel
from vertexflow.config import RunConfig
from vertexflow.mesh import Tissue
from vertexflow.io import open_trajectory
from vertexflow.runner import resume_run


@pytest.fixture
def small_is_large(monkeypatch):
    """150-cell tissues take the paths of 10^4-cell ones: threads and renumbering.
    Yields the number of parallel steps taken and of renumberings that moved something."""
    monkeypatch.setattr(defaults, "PARALLEL_MIN_CELLS", 100)
    monkeypatch.setattr(defaults, "RENUMBER_MIN_CELLS", 100)
    monkeypatch.setattr(defaults, "RENUMBER_EVERY", 500)
    counts = {"parallel": 0, "renumbered": 0}
    advance, renumber = parallel.advance_parallel, Tissue.renumber

    def counted_advance(*args):
        counts["parallel"] += 1
        return advance(*args)

    def counted_renumber(tissue):
        moved = renumber(tissue)
        counts["renumbered"] += moved
        return moved

    monkeypatch.setattr(parallel, "advance_parallel", counted_advance)
    monkeypatch.setattr(Tissue, "renumber", counted_renumber)
    return counts


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="the threaded kernel needs two")
def test_a_split_large_tissue_run_resumes_bit_for_bit(tmp_path, small_is_large):
    config = RunConfig(init="voronoi", cells=150, beta=0.45, steps=2000, seed=3,
                       record_every=100, frame_every=500)
    quiet_run(config, tmp_path / "full.h5")
    quiet_run(config.replace(steps=1000), tmp_path / "split.h5")
    resume_run(tmp_path / "split.h5", steps=config.steps, progress=False)
    assert small_is_large["parallel"] > 0 and small_is_large["renumbered"] > 0
    with open_trajectory(tmp_path / "full.h5") as a, open_trajectory(tmp_path / "split.h5") as b:
        assert a.observables["n_T1"][-1] > 0, "no flip: the test checks nothing of the T1 path"
        assert_same_trajectory(a, b)
