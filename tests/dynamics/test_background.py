"""The one-thread kernel with vectorized T1 trials (vertexflow._kernels.integrate
.advance_vectorized), compiled on another core while a run steps and taken at a record:
the same flips and positions bit for bit as the kernel that tries flips one by one."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow import defaults
from vertexflow._kernels import integrate
from vertexflow.dynamics import background


def _run(kernel, rule, steps=600, shape="edge"):
    tissue = vf.voronoi(150, seed=4)
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.45, shape_tensor=shape), t1_rule=rule)
    sim._one_thread = kernel
    sim.run(steps)
    return tissue.positions.copy(), tissue.he_next.copy(), sim.t1.n_total


@pytest.mark.parametrize("rule", ["lengthening", "energy"])
def test_both_kernels_make_the_same_flips_bit_for_bit(rule):
    one_by_one = _run(integrate.advance, rule)
    vectorized = _run(integrate.advance_vectorized, rule)
    assert one_by_one[2] > 5, "too few flips: the test checks little"
    for a, b in zip(one_by_one, vectorized):
        assert np.array_equal(a, b)


def test_a_run_switches_at_a_record_once_compiled_and_nothing_changes(monkeypatch):
    monkeypatch.setattr(defaults, "VECTORIZED_TRIALS_MIN_CELLS", 100)
    tissue = vf.voronoi(150, seed=4)
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.45), record_every=100)
    sim.run(300)  # its records ask for the kernel: compiled (or loaded) in the background
    background.wait(timeout=120)
    sim.run(300)
    assert sim._one_thread is integrate.advance_vectorized
    monkeypatch.setattr(defaults, "VECTORIZED_TRIALS_MIN_CELLS", 10**9)
    ref = vf.Simulation(vf.voronoi(150, seed=4), vf.VertexModel(beta=0.45), record_every=100)
    ref.run(600)
    assert ref._one_thread is integrate.advance
    assert np.array_equal(ref.tissue.positions, tissue.positions)
    assert ref.t1.n_total == sim.t1.n_total > 5


@pytest.mark.parametrize("cells, rule, shape", [(150, "fixed", "edge"),
                                                (150, "lengthening", "area_inertia"),
                                                (60, "lengthening", "edge")])
def test_runs_the_vectorized_trials_do_not_help_keep_their_kernel(monkeypatch, cells, rule,
                                                                   shape):
    monkeypatch.setattr(defaults, "VECTORIZED_TRIALS_MIN_CELLS", 100)
    sim = vf.Simulation(vf.voronoi(cells, seed=4), vf.VertexModel(beta=0.45, shape_tensor=shape),
                        t1_rule=rule, record_every=50)
    sim.run(300)
    background.wait(timeout=120)
    sim.run(300)
    assert sim._one_thread is integrate.advance
