"""The stress-free preparation (supplement Sec. I.B)."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.dynamics.preparation import prepare_stress_free, traceless_scale_factor


# ---------------------------------------------------------------------- preparation
def test_scale_factor_makes_the_stress_traceless():
    tissue = vf.voronoi(200, seed=1)
    model = vf.VertexModel(beta=0.0)
    lam = traceless_scale_factor(tissue, model)
    tissue.positions *= lam
    tissue.box = tissue.box.scaled(lam)
    assert np.trace(model.tissue_stress(tissue)) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("builder", [vf.hexagonal, vf.voronoi])
def test_stress_free_preparation(builder):
    tissue = builder(100, seed=2)
    report = prepare_stress_free(tissue, vf.VertexModel(beta=0.3))
    assert report.converged and report.rounds >= 1
    assert np.abs(vf.VertexModel(beta=0.0).tissue_stress(tissue)).max() < 0.01
    tissue.validate()


def test_preparation_refuses_a_free_tissue():
    with pytest.raises(vf.ParameterError, match="periodic box"):
        prepare_stress_free(vf.single_cell(), vf.VertexModel(beta=0.0))
