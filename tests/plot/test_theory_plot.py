"""plot_shape_ramps: ramps beside the theory curves."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow import theory
from vertexflow.dynamics import ShapeRamp
from vertexflow.plot import plot_shape_ramps, theory_curves


def test_theory_curves_are_the_theory_functions():
    c = theory_curves(0.02, 1.0, n=50)
    k = 30
    assert c["q"][k] == pytest.approx(theory.single_cell_equilibrium(c["beta"][k]).q)
    assert c["beta"][-1] == pytest.approx(theory.edge_collapse_beta())
    assert c["theta_rhombus"][0] == pytest.approx(60, abs=1e-3)
    assert np.all(c["L_min_pi"] >= c["L_min_0"] - 1e-12)


def test_plot_shape_ramps_draws_four_panels_and_refuses_nothing_to_draw():
    beta = np.array([0.2, 0.3])
    ramp = ShapeRamp(beta, np.array([0.1, 0.5]), np.array([0.3, 1e-4]), np.array([6.0, 4.0]),
                     np.array([120.0, 60.0]), np.array([3.0, 3.0]), np.array([0, 0]))
    fig = plot_shape_ramps({"one": ramp})
    assert len(fig.axes) == 4
    drawn = [line for line in fig.axes[0].lines if line.get_label() == "one"][0]
    np.testing.assert_allclose(drawn.get_ydata(), ramp.q)
    with pytest.raises(vf.ParameterError, match="no ramps to draw"):
        plot_shape_ramps({})
