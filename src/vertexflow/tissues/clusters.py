"""The four-cell systems of the supplement (Sec. II.C, Fig. S5c-d; Movies S4 and S6).

* :func:`four_cell_cluster`: four regular hexagons in a free 2 x 2 cluster (main text
  Fig. 1a), whose central edge is shared by the two middle cells and can make a T1;
* :func:`four_cell_periodic`: the 2 x 2 periodic honeycomb, four cells in a periodic box.

Cells are regular hexagons of unit area (A0 = 1; lengths sqrt(A0)); the Gaussian vertex
noise of standard deviation ``noise`` is drawn from ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

import numpy as np

from ..defaults import NOISE
from ..mesh import Box, Tissue
from ..validation import require_number
from .lattices import HEX_RADIUS, hexagonal, merge_periodic_points


def four_cell_cluster(noise: float = NOISE, seed=None) -> Tissue:
    """Four free regular unit-area hexagons, two rows of two offset by half a cell (no box).

    The bottom-right and top-left cells share the central edge, each of whose 3-fold
    end vertices joins three cells; the other two cells touch only after a T1 of that edge.
    """
    noise = require_number("noise", noise, minimum=0)
    R = HEX_RADIUS
    w = np.sqrt(3.0) * R
    centres = np.array([[0.0, 0.0], [w, 0.0], [0.5 * w, 1.5 * R], [1.5 * w, 1.5 * R]])
    angles = np.deg2rad(90.0 + 60.0 * np.arange(6))
    corners = R * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    points = (centres[:, None, :] + corners[None, :, :]).reshape(-1, 2)
    vertex_of, positions = merge_periodic_points(points, Box.free(), tol=1e-6 * R)
    if noise:
        positions = positions + np.random.default_rng(seed).normal(0.0, noise, positions.shape)
    return Tissue.from_polygons(positions, vertex_of.reshape(4, 6), Box.free())


def four_cell_periodic(noise: float = NOISE, seed=None) -> Tissue:
    """The 2 x 2 periodic honeycomb of regular unit-area hexagons (Movie S6)."""
    return hexagonal(shape=(2, 2), noise=noise, seed=seed)
