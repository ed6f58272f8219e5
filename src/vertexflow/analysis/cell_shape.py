"""Polygon shape of small systems: the shortest edge L_min, the number of edges per cell
and the smallest cell angle theta_M (supplement Sec. II.C, Fig. S5a-c).

Edges shorter than a threshold (by default the Z threshold 0.01, the distance below which
vertices count as one for Z) have *vanished*: their end vertices are merged into one
corner at their mean before edges and angles are counted, so a hexagon whose two short
edges have collapsed counts 4 edges and its acute angle is 60 degrees.  Lengths in
sqrt(A0), angles in degrees.  These run cell by cell in Python, meant for the few cells
of the small systems and for occasional frames of a sheet.
"""

from __future__ import annotations

import numpy as np

from ..defaults import Z_THRESHOLD
from ..mesh import Geometry, cell_polygons
from ..validation import require_number
from ._common import geometry_of


def min_edge_length(tissue, geom: Geometry | None = None) -> float:
    """L_min: the shortest edge of the tissue (sqrt(A0)), before any merging."""
    geom = geometry_of(tissue, geom)
    return float(geom.edge_len[tissue.he_cell >= 0].min())


def cell_corners(tissue, threshold: float = Z_THRESHOLD, geom: Geometry | None = None) -> list:
    """Every cell as the polygon of its corners, (k, 2) arrays counterclockwise: runs of
    consecutive vertices joined by edges shorter than ``threshold`` become one corner at
    their mean (unwrapped; a cell whose edges are all short is one corner)."""
    threshold = require_number("threshold", threshold, minimum=0)
    geom = geometry_of(tissue, geom)
    polygons = cell_polygons(tissue, geom)
    out = []
    for c in range(tissue.n_cells):
        pts = polygons.polygon(c)
        short = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T) < threshold  # edge k -> k+1
        if short.all():
            out.append(pts.mean(axis=0, keepdims=True))
            continue
        start = int(np.flatnonzero(~short)[0]) + 1  # a point whose incoming edge is long
        corners, group = [], []
        for k in range(start, start + len(pts)):
            group.append(pts[k % len(pts)])
            if not short[k % len(pts)]:
                corners.append(np.mean(group, axis=0))
                group = []
        out.append(np.array(corners))
    return out


def edges_per_cell(tissue, threshold: float = Z_THRESHOLD, geom: Geometry | None = None) -> float:
    """Mean number of edges per cell longer than ``threshold`` (N_edge of Fig. S5b)."""
    return float(np.mean([len(c) for c in cell_corners(tissue, threshold, geom)]))


def corner_angles(corners: np.ndarray) -> np.ndarray:
    """Interior angles (degrees) of a counterclockwise polygon (k, 2): 180 minus the
    signed turning angle at each corner, so a reflex corner comes out above 180."""
    e_in = corners - np.roll(corners, 1, axis=0)
    e_out = np.roll(corners, -1, axis=0) - corners
    turn = np.arctan2(e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0],
                      np.sum(e_in * e_out, axis=1))
    return 180.0 - np.degrees(turn)


def min_cell_angle(tissue, threshold: float = Z_THRESHOLD, geom: Geometry | None = None) -> float:
    """theta_M: the smallest interior angle of any cell (degrees), corners merged as in
    :func:`cell_corners` (120 for a regular hexagon, 60 for the calisson)."""
    return float(min(corner_angles(c).min() for c in cell_corners(tissue, threshold, geom)
                     if len(c) >= 3))
