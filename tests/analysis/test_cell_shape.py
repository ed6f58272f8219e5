"""L_min, edges per cell and theta_M on polygons whose values are known exactly."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.analysis import cell_corners, edges_per_cell, min_cell_angle, min_edge_length
from vertexflow.analysis.cell_shape import corner_angles


def _cell(points):
    return vf.from_arrays(np.asarray(points, dtype=float), [list(range(len(points)))])


def test_regular_hexagon_and_rhombile_tiling():
    hexagon = vf.single_cell(noise=0.0)
    side = np.sqrt(2 / (3 * np.sqrt(3)))
    assert min_edge_length(hexagon) == pytest.approx(side)
    assert edges_per_cell(hexagon) == 6 and min_cell_angle(hexagon) == pytest.approx(120)
    rhombile = vf.rhombile((2, 2))  # crosses the periodic boundary
    assert edges_per_cell(rhombile) == 4 and min_cell_angle(rhombile) == pytest.approx(60)


def test_short_edges_merge_into_one_corner_at_their_mean():
    # a unit square whose corner (1, 1) is split by an edge of length 0.004
    cell = _cell([[0, 0], [1, 0], [1, 0.998], [0.998, 1], [0, 1]])
    assert min_edge_length(cell) == pytest.approx(np.hypot(0.002, 0.002))
    assert edges_per_cell(cell) == 4
    assert np.abs(cell_corners(cell)[0] - [0.999, 0.999]).sum(axis=1).min() < 1e-12
    assert min_cell_angle(cell) == pytest.approx(90, abs=0.2)
    assert edges_per_cell(cell, threshold=0.001) == 5  # a smaller threshold keeps it


def test_reflex_corner_angle_exceeds_180():
    arrow = _cell([[0, 0], [2, 0], [2, 2], [1, 1], [0, 2]])
    angles = np.sort(np.array([90, 90, 45, 270, 45], dtype=float))
    np.testing.assert_allclose(np.sort(corner_angles(cell_corners(arrow)[0])), angles)
    assert min_cell_angle(arrow) == pytest.approx(45)


def test_bad_threshold_is_refused():
    with pytest.raises(vf.ParameterError, match="threshold = -1"):
        edges_per_cell(vf.single_cell(), threshold=-1)
