"""Mean elongation q."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow import analysis as ob
from vertexflow.errors import ParameterError



# ---------------------------------------------------------------------- elongation
def test_mean_elongation():
    hexa = vf.hexagonal(100, noise=0)
    assert ob.mean_elongation(vf.compute_geometry(hexa)) < 1e-12
    tissue = vf.voronoi(200, seed=1)
    geom = vf.compute_geometry(tissue, "vertex_inertia")
    assert ob.mean_elongation(geom) == pytest.approx(np.mean(vf.elongation(geom.q_edge)))
    assert ob.mean_elongation(geom, "active") == pytest.approx(
        np.mean(vf.elongation(geom.q_active)))
    with pytest.raises(ParameterError, match="tensor"):
        ob.mean_elongation(geom, "area")
    with pytest.raises(ParameterError, match="Geometry"):
        ob.mean_elongation(tissue)
