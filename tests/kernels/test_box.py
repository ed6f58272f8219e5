"""The minimum image in constant time (issue 9, defect 11): far points never loop."""

import time

import numpy as np
import pytest

import vertexflow as vf
from vertexflow._kernels import box as kbox
from vertexflow.mesh import Box


def test_min_image_is_constant_time_and_far_points_are_nan_in_the_kernels():
    box = Box.periodic_box(10.0, 8.0, strain=0.3)
    rows = [(1e12, 3.0), (3.0, 1e12), (1e300, 1e300), (np.inf, 0.0), (0.2, -0.1), (14.0, 5.0)]
    start = time.monotonic()
    out = np.array([kbox.min_image(dx, dy, box.vector) for dx, dy in rows])
    assert time.monotonic() - start < 5
    assert np.all(np.isnan(out[:4]))
    np.testing.assert_allclose(out[4], (0.2, -0.1))
    np.testing.assert_allclose(out[5], (14.0 - 0.3 * 8.0 - 10.0, -3.0))


def test_box_displacement_reduces_any_finite_vector():
    box = Box.periodic_box(10.0, 8.0, strain=0.3)
    d = box.displacement(np.zeros((3, 2)), np.array([[1e12, 3.0], [3.0, 1e12], [-41.2, 17.9]]))
    assert np.all(np.abs(d) <= [5.0, 4.0])


def test_a_vertex_sent_far_away_stops_the_run_as_a_blow_up():
    vf.Simulation(vf.hexagonal(100, seed=1), vf.VertexModel()).run(1)  # compiled: time the step
    sim = vf.Simulation(vf.hexagonal(100, seed=1), vf.VertexModel())
    sim.tissue.positions[7] = 1e12
    start = time.monotonic()
    with pytest.raises(vf.SimulationError, match="blew up at step 0"):
        sim.run(10)
    assert time.monotonic() - start < 5


@pytest.mark.parametrize("strain", [0.0, 0.3, -0.45])
def test_wrapping_points_leaves_those_inside_and_moves_the_others_as_the_point_rule(strain):
    """wrap_positions skips the points strictly inside the box: it must give, bit for bit,
    what ``wrap`` gives every point, including those on the box edges, just outside, far
    outside, at -0.0 and NaN; and the result lies in [0, Lx) x [0, Ly)."""
    box = Box.periodic_box(10.0, 8.0, strain=strain)
    rng = np.random.default_rng(3)
    tiny = np.nextafter(0.0, 1.0)
    special = [(0.0, 0.0), (-0.0, 4.0), (3.0, -0.0), (10.0, 4.0), (4.0, 8.0), (tiny, tiny),
               (np.nextafter(10.0, 0.0), np.nextafter(8.0, 0.0)), (-1e-17, 4.0),
               (5.0, 8.0 + 1e-15), (-37.3, 91.2), (1e6, -3e5), (np.nan, 1.0), (2.0, np.inf)]
    points = np.vstack([rng.uniform([-12.0, -9.0], [22.0, 17.0], size=(2000, 2)),
                        rng.uniform([0.0, 0.0], [10.0, 8.0], size=(2000, 2)), special])
    expected = np.array([kbox.wrap(x, y, box.vector) for x, y in points])
    wrapped = points.copy()
    box.wrap(wrapped)
    assert np.array_equal(wrapped.view(np.int64), expected.view(np.int64))
    finite = np.isfinite(points).all(axis=1)
    inside = wrapped[finite]
    assert np.all((inside >= 0.0) & (inside < [10.0, 8.0]))
    assert np.count_nonzero(np.any(wrapped != points, axis=1)) > 1000, "nothing was moved"
