"""Cell geometry: edge vectors, areas, perimeters, centres and the three shape tensors.

One numba kernel, :func:`cell_geometry_kernel`, walks every cell's boundary once and
computes everything the forces and observables need.  Each edge vector is the minimum
image (through the box) of ``r[tgt] - r[src]``, and a cell's vertices are unwrapped by
summing these vectors from its first vertex, so cells crossing the periodic boundary are
handled exactly.

Shape tensors (main text Eq. 3 and supplement Sec. IV; ``q = sqrt(2 tr Q^2)``):

* ``edge`` (default): ``Q = (sum_k l_k t_k (x) t_k)/P - I/2``;
* ``vertex_inertia``: ``M = sum_i rho_i (x) rho_i`` about the vertex mean,
  ``Q = 1/2 [M/tr M - I/2]``;
* ``area_inertia``: ``M = int (|r|^2 I - r (x) r) d^2r`` about the area centroid,
  ``Q = 5/8 [I/2 - M/tr M]``.

Q is symmetric and traceless, so kernels store only ``(Q_xx, Q_xy)``.
Lengths are in sqrt(A0), areas in A0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .box import min_image, wrap
from .errors import ParameterError

#: Names of the shape tensors and the integer codes the kernels use.
SHAPE_TENSORS = {"edge": 0, "vertex_inertia": 1, "area_inertia": 2}


def shape_tensor_code(name: str) -> int:
    """The kernel code of the shape tensor ``name``; a clear error for an unknown name."""
    try:
        return SHAPE_TENSORS[name]
    except KeyError:
        raise ParameterError(
            f"unknown shape tensor {name!r}; valid ones are {', '.join(SHAPE_TENSORS)}"
        ) from None


@njit(cache=True, error_model="numpy")
def cell_geometry_kernel(positions, he_src, he_tgt, he_next, cell_he, box, shape_code,
                         edge_vec, edge_len, area, perimeter, q_edge, q_active, centre):
    """Walk every cell once; fill the output arrays; return the first bad cell or -1.

    Outputs: ``edge_vec`` (H, 2) and ``edge_len`` (H,) for every half-edge of a cell;
    ``area``, ``perimeter`` (C,); ``q_edge`` (C, 2) the edge shape tensor (Q_xx, Q_xy);
    ``q_active`` (C, 2) the tensor of ``shape_code`` (0 edge, 1 vertex inertia, 2 area
    inertia); ``centre`` (C, 2) the vertex mean wrapped into the box.  A cell whose
    signed area is not positive and finite (inverted, degenerate or NaN) is reported by
    returning the index of the first such cell (all cells are still computed).
    """
    n_cells = cell_he.shape[0]
    bad = -1
    for c in range(n_cells):
        h0 = cell_he[c]
        ox = 0.0
        oy = 0.0
        a2 = 0.0
        per = 0.0
        sxx = 0.0
        sxy = 0.0
        mx = 0.0
        my = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        cxn = 0.0
        cyn = 0.0
        ixx = 0.0
        ixy = 0.0
        iyy = 0.0
        n = 0
        h = h0
        while True:
            s = he_src[h]
            t = he_tgt[h]
            dx, dy = min_image(positions[t, 0] - positions[s, 0],
                               positions[t, 1] - positions[s, 1], box)
            length = np.sqrt(dx * dx + dy * dy)
            edge_vec[h, 0] = dx
            edge_vec[h, 1] = dy
            edge_len[h] = length
            nx = ox + dx
            ny = oy + dy
            cross = ox * ny - nx * oy
            a2 += cross
            per += length
            sxx += dx * dx / length
            sxy += dx * dy / length
            mx += ox
            my += oy
            if shape_code == 1:
                mxx += ox * ox
                mxy += ox * oy
                myy += oy * oy
            elif shape_code == 2:
                cxn += (ox + nx) * cross
                cyn += (oy + ny) * cross
                ixx += (ox * ox + ox * nx + nx * nx) * cross
                iyy += (oy * oy + oy * ny + ny * ny) * cross
                ixy += (ox * ny + 2.0 * ox * oy + 2.0 * nx * ny + nx * oy) * cross
            ox = nx
            oy = ny
            n += 1
            h = he_next[h]
            if h == h0:
                break
        a = 0.5 * a2
        area[c] = a
        perimeter[c] = per
        if bad < 0 and (not (a > 0.0) or not np.isfinite(a) or not np.isfinite(per)):
            bad = c
        q_edge[c, 0] = sxx / per - 0.5
        q_edge[c, 1] = sxy / per
        mx /= n
        my /= n
        s0 = he_src[h0]
        centre[c, 0], centre[c, 1] = wrap(positions[s0, 0] + mx, positions[s0, 1] + my, box)
        if shape_code == 0:
            q_active[c, 0] = q_edge[c, 0]
            q_active[c, 1] = q_edge[c, 1]
        elif shape_code == 1:
            mxx -= n * mx * mx
            mxy -= n * mx * my
            myy -= n * my * my
            tr = mxx + myy
            q_active[c, 0] = 0.5 * (mxx / tr - 0.5)
            q_active[c, 1] = 0.5 * mxy / tr
        else:
            cx = cxn / (6.0 * a)
            cy = cyn / (6.0 * a)
            jxx = ixx / 12.0 - a * cx * cx
            jyy = iyy / 12.0 - a * cy * cy
            jxy = ixy / 24.0 - a * cx * cy
            tr = jxx + jyy
            q_active[c, 0] = 0.625 * (jxx / tr - 0.5)
            q_active[c, 1] = 0.625 * jxy / tr
    return bad


@dataclass
class Geometry:
    """Per-cell and per-half-edge geometry of a tissue (the output of :func:`compute_geometry`).

    ``q_edge`` and ``q_active`` hold (Q_xx, Q_xy); use :func:`as_tensors` for (C, 2, 2).
    """

    edge_vec: np.ndarray
    edge_len: np.ndarray
    area: np.ndarray
    perimeter: np.ndarray
    q_edge: np.ndarray
    q_active: np.ndarray
    centre: np.ndarray

    @classmethod
    def empty(cls, n_half_edges: int, n_cells: int) -> "Geometry":
        return cls(np.zeros((n_half_edges, 2)), np.zeros(n_half_edges), np.zeros(n_cells),
                   np.zeros(n_cells), np.zeros((n_cells, 2)), np.zeros((n_cells, 2)),
                   np.zeros((n_cells, 2)))


def fill_geometry(tissue, geom: Geometry, shape_code: int) -> int:
    """Run :func:`cell_geometry_kernel` on ``tissue`` into ``geom``; return the bad cell or -1."""
    return cell_geometry_kernel(
        tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_next, tissue.cell_he,
        tissue.box.params, shape_code, geom.edge_vec, geom.edge_len, geom.area,
        geom.perimeter, geom.q_edge, geom.q_active, geom.centre,
    )


def compute_geometry(tissue, shape_tensor: str = "edge") -> Geometry:
    """All geometry of ``tissue`` for the shape tensor ``shape_tensor``.

    Inverted cells are not an error here: their areas come out negative.
    """
    geom = Geometry.empty(tissue.n_half_edges, tissue.n_cells)
    fill_geometry(tissue, geom, shape_tensor_code(shape_tensor))
    return geom


def as_tensors(q: np.ndarray) -> np.ndarray:
    """(C, 2) arrays of (Q_xx, Q_xy) as symmetric traceless (C, 2, 2) tensors."""
    out = np.empty((q.shape[0], 2, 2))
    out[:, 0, 0] = q[:, 0]
    out[:, 1, 1] = -q[:, 0]
    out[:, 0, 1] = out[:, 1, 0] = q[:, 1]
    return out


def cell_areas(tissue) -> np.ndarray:
    """Signed cell areas A_J (units of A0); positive for counterclockwise cells."""
    return compute_geometry(tissue).area


def cell_perimeters(tissue) -> np.ndarray:
    """Cell perimeters P_J = sum of edge lengths (units of sqrt(A0))."""
    return compute_geometry(tissue).perimeter


def cell_centres(tissue) -> np.ndarray:
    """Vertex-averaged cell centres (C, 2), wrapped into the box."""
    return compute_geometry(tissue).centre


def shape_tensors(tissue, shape_tensor: str = "edge") -> np.ndarray:
    """Cell shape tensors Q_J as (C, 2, 2) arrays (main text Eq. 3, supplement Sec. IV)."""
    return as_tensors(compute_geometry(tissue, shape_tensor).q_active)


def elongation(q: np.ndarray) -> np.ndarray:
    """Cell elongation ``q_J = sqrt(2 tr Q_J^2) = 2 sqrt(Q_xx^2 + Q_xy^2)`` from (C, 2) or (C, 2, 2)."""
    q = np.asarray(q)
    if q.ndim == 3:
        q = np.stack([q[:, 0, 0], q[:, 0, 1]], axis=1)
    return 2.0 * np.hypot(q[:, 0], q[:, 1])
