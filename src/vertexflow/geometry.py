"""Cell geometry: edge vectors, areas, perimeters, centres and the three shape tensors.

Two numba kernels compute everything the forces and observables need:
:func:`edge_vectors_kernel` takes every edge vector once as the minimum image (through
the box) of ``r[tgt] - r[src]``, and :func:`cell_shape_kernel` walks each cell's boundary,
unwrapping its vertices by summing these vectors from its first vertex, so cells crossing
the periodic boundary are handled exactly.

Shape tensors (main text Eq. 3 and supplement Sec. IV; ``q = sqrt(2 tr Q^2)``):

* ``edge`` (default): ``Q = (sum_k l_k t_k (x) t_k)/P - I/2``;
* ``vertex_inertia``: ``M = sum_i rho_i (x) rho_i`` about the vertex mean,
  ``Q = 1/2 [M/tr M - I/2]``;
* ``area_inertia``: ``M = int (|r|^2 I - r (x) r) d^2r`` about the area centroid,
  ``Q = 5/8 [I/2 - M/tr M]``.

Q is symmetric and traceless, so kernels store only ``(Q_xx, Q_xy)``.  The hot kernels
cast indices to ``uint64`` so that numba emits no negative-index wraparound (about 40%
faster on the edge pass).
Lengths are in sqrt(A0), areas in A0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, uint64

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


@njit(cache=True, inline="always", error_model="numpy")
def update_edge(positions, he_src, he_tgt, he_twin, h, box, edge_vec, edge_len, edge_inv):
    """Store the vector, length and inverse length of half-edge ``h`` and its twin;
    return the length."""
    t = uint64(he_twin[h])
    s = uint64(he_src[h])
    e = uint64(he_tgt[h])
    dx, dy = min_image(positions[e, 0] - positions[s, 0], positions[e, 1] - positions[s, 1], box)
    length = np.sqrt(dx * dx + dy * dy)
    inv = 1.0 / length
    edge_vec[h, 0] = dx
    edge_vec[h, 1] = dy
    edge_vec[t, 0] = -dx
    edge_vec[t, 1] = -dy
    edge_len[h] = length
    edge_len[t] = length
    edge_inv[h] = inv
    edge_inv[t] = inv
    return length


@njit(cache=True, error_model="numpy")
def edge_vectors_kernel(positions, he_src, he_tgt, he_twin, edges, box,
                        edge_vec, edge_len, edge_inv, short):
    """Minimum-image vector ``r[tgt] - r[src]``, length and inverse length of every edge.

    ``edges`` lists one half-edge of each edge (``h < twin[h]``); its twin gets the
    opposite vector.  One pass over edges, so each square root is taken once.  Returns
    the number of edges shorter than ``short`` (the T1 threshold; 0 counts none), so
    that the time step skips the T1 sweep when there is nothing to flip.
    """
    n_short = 0
    for k in range(edges.shape[0]):
        if update_edge(positions, he_src, he_tgt, he_twin, uint64(edges[k]), box,
                       edge_vec, edge_len, edge_inv) < short:
            n_short += 1
    return n_short


@njit(cache=True, error_model="numpy")
def _inertia_q(edge_vec, he_next, h0, shape_code, area):
    """(Q_xx, Q_xy) of the vertex-inertia (code 1) or area-inertia (code 2) tensor of the
    cell whose boundary starts at ``h0``; ``area`` is its signed area."""
    ox = 0.0
    oy = 0.0
    n = 0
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
    h = h0
    while True:
        nx = ox + edge_vec[h, 0]
        ny = oy + edge_vec[h, 1]
        cross = ox * ny - nx * oy
        mx += ox
        my += oy
        mxx += ox * ox
        mxy += ox * oy
        myy += oy * oy
        cxn += (ox + nx) * cross
        cyn += (oy + ny) * cross
        ixx += (ox * ox + ox * nx + nx * nx) * cross
        iyy += (oy * oy + oy * ny + ny * ny) * cross
        ixy += (ox * ny + 2.0 * ox * oy + 2.0 * nx * ny + nx * oy) * cross
        ox = nx
        oy = ny
        n += 1
        h = uint64(he_next[h])
        if h == h0:
            break
    if shape_code == 1:  # M = sum rho rho about the vertex mean; Q = 1/2 (M/trM - I/2)
        mx /= n
        my /= n
        mxx -= n * mx * mx
        mxy -= n * mx * my
        myy -= n * my * my
        tr = mxx + myy
        return 0.5 * (mxx / tr - 0.5), 0.5 * mxy / tr
    # J = int r r about the centroid; M = tr(J) I - J, so Q = 5/8 (I/2 - M/trM) = 5/8 (J/trJ - I/2)
    cx = cxn / (6.0 * area)
    cy = cyn / (6.0 * area)
    jxx = ixx / 12.0 - area * cx * cx
    jyy = iyy / 12.0 - area * cy * cy
    jxy = ixy / 24.0 - area * cx * cy
    tr = jxx + jyy
    return 0.625 * (jxx / tr - 0.5), 0.625 * jxy / tr


@njit(cache=True, inline="always", error_model="numpy")
def _edge_shape(he_next, cell_he, edge_vec, edge_len, edge_inv, area, perimeter, q_edge, c):
    """Area, perimeter and edge shape tensor of cell ``c`` (the hot part of the walk);
    returns whether the signed area is positive and finite."""
    h0 = uint64(cell_he[c])
    ox = 0.0
    oy = 0.0
    a2 = 0.0
    per = 0.0
    sxx = 0.0
    sxy = 0.0
    h = h0
    while True:
        dx = edge_vec[h, 0]
        dy = edge_vec[h, 1]
        inv = edge_inv[h]
        nx = ox + dx
        ny = oy + dy
        a2 += ox * ny - nx * oy
        per += edge_len[h]
        sxx += dx * dx * inv
        sxy += dx * dy * inv
        ox = nx
        oy = ny
        h = uint64(he_next[h])
        if h == h0:
            break
    a = 0.5 * a2
    area[c] = a
    perimeter[c] = per
    inv_per = 1.0 / per
    q_edge[c, 0] = sxx * inv_per - 0.5
    q_edge[c, 1] = sxy * inv_per
    return a > 0.0 and np.isfinite(a) and np.isfinite(per)


@njit(cache=True, error_model="numpy")
def _centre(positions, he_src, he_next, cell_he, box, edge_vec, c):
    """Vertex mean of cell ``c``, wrapped into the box."""
    h0 = uint64(cell_he[c])
    ox = 0.0
    oy = 0.0
    mx = 0.0
    my = 0.0
    n = 0
    h = h0
    while True:
        mx += ox
        my += oy
        ox += edge_vec[h, 0]
        oy += edge_vec[h, 1]
        n += 1
        h = uint64(he_next[h])
        if h == h0:
            break
    s0 = uint64(he_src[h0])
    return wrap(positions[s0, 0] + mx / n, positions[s0, 1] + my / n, box)


@njit(cache=True, inline="always", error_model="numpy")
def _cell_extras(positions, he_src, he_next, cell_he, box, shape_code, with_centre,
                 edge_vec, area, q_edge, q_active, centre, c):
    """The centre (if ``with_centre``) and the active shape tensor of cell ``c``."""
    if with_centre:
        centre[c, 0], centre[c, 1] = _centre(positions, he_src, he_next, cell_he, box, edge_vec, c)
    if shape_code == 0:
        q_active[c, 0] = q_edge[c, 0]
        q_active[c, 1] = q_edge[c, 1]
    else:
        q_active[c, 0], q_active[c, 1] = _inertia_q(edge_vec, he_next, uint64(cell_he[c]),
                                                    shape_code, area[c])


@njit(cache=True, inline="always", error_model="numpy")
def update_cell(positions, he_src, he_next, cell_he, box, shape_code, with_centre,
                edge_vec, edge_len, edge_inv, area, perimeter, q_edge, q_active, centre, c):
    """Fill the outputs of :func:`cell_shape_kernel` for cell ``c`` alone; return whether
    its signed area is positive and finite."""
    ok = _edge_shape(he_next, cell_he, edge_vec, edge_len, edge_inv, area, perimeter, q_edge, c)
    _cell_extras(positions, he_src, he_next, cell_he, box, shape_code, with_centre, edge_vec,
                 area, q_edge, q_active, centre, c)
    return ok


@njit(cache=True, error_model="numpy")
def cell_shape_kernel(positions, he_src, he_next, cell_he, box, shape_code, with_centre,
                      edge_vec, edge_len, edge_inv, area, perimeter, q_edge, q_active, centre):
    """Walk every cell over the edge vectors; fill the per-cell outputs.

    Outputs: ``area``, ``perimeter`` (C,); ``q_edge`` (C, 2) the edge shape tensor
    (Q_xx, Q_xy); ``q_active`` (C, 2) the tensor of ``shape_code`` (0 edge, 1 vertex
    inertia, 2 area inertia); ``centre`` (C, 2) the vertex mean wrapped into the box
    (filled only if ``with_centre``: the time step does not need it).  Vertices are
    unwrapped by summing edge vectors from the cell's first vertex.  The centres and
    inertia tensors take walks of their own, so that the default walk stays tight.
    Returns the first cell whose signed area is not positive and finite (inverted,
    degenerate or NaN), or -1; all cells are computed either way.
    """
    n_cells = cell_he.shape[0]
    bad = -1
    for ci in range(n_cells):
        c = uint64(ci)
        if not _edge_shape(he_next, cell_he, edge_vec, edge_len, edge_inv, area, perimeter,
                           q_edge, c) and bad < 0:
            bad = ci
    # per-cell calls pass every array argument, so they are kept out of the default path
    if with_centre:
        for ci in range(n_cells):
            c = uint64(ci)
            centre[c, 0], centre[c, 1] = _centre(positions, he_src, he_next, cell_he, box,
                                                 edge_vec, c)
    if shape_code == 0:
        q_active[:, :] = q_edge
    else:
        for ci in range(n_cells):
            c = uint64(ci)
            q_active[c, 0], q_active[c, 1] = _inertia_q(edge_vec, he_next, uint64(cell_he[c]),
                                                        shape_code, area[c])
    return bad


@njit(cache=True, error_model="numpy")
def geometry_kernel(positions, he_src, he_tgt, he_next, he_twin, cell_he, edges, box, shape_code,
                    with_centre, edge_vec, edge_len, edge_inv, area, perimeter, q_edge, q_active,
                    centre, short):
    """:func:`edge_vectors_kernel` then :func:`cell_shape_kernel`.

    Returns ``(bad, n_short)``: the first bad cell or -1, and the number of edges shorter
    than ``short``."""
    n_short = edge_vectors_kernel(positions, he_src, he_tgt, he_twin, edges, box, edge_vec,
                                  edge_len, edge_inv, short)
    bad = cell_shape_kernel(positions, he_src, he_next, cell_he, box, shape_code, with_centre,
                             edge_vec, edge_len, edge_inv, area, perimeter, q_edge, q_active, centre)
    return bad, n_short


@dataclass
class Geometry:
    """Per-cell and per-half-edge geometry of a tissue (the output of :func:`compute_geometry`).

    ``q_edge`` and ``q_active`` hold (Q_xx, Q_xy); use :func:`as_tensors` for (C, 2, 2).
    """

    edge_vec: np.ndarray
    edge_len: np.ndarray
    edge_inv: np.ndarray
    area: np.ndarray
    perimeter: np.ndarray
    q_edge: np.ndarray
    q_active: np.ndarray
    centre: np.ndarray

    @classmethod
    def empty(cls, n_half_edges: int, n_cells: int) -> "Geometry":
        return cls(np.zeros((n_half_edges, 2)), np.zeros(n_half_edges), np.zeros(n_half_edges),
                   np.zeros(n_cells),
                   np.zeros(n_cells), np.zeros((n_cells, 2)), np.zeros((n_cells, 2)),
                   np.zeros((n_cells, 2)))


def fill_geometry(tissue, geom: Geometry, shape_code: int) -> int:
    """Run :func:`geometry_kernel` on ``tissue`` into ``geom``; return the bad cell or -1."""
    return geometry_kernel(
        tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_next, tissue.he_twin,
        tissue.cell_he, tissue.edges, tissue.box.params, shape_code, True, geom.edge_vec,
        geom.edge_len, geom.edge_inv, geom.area, geom.perimeter, geom.q_edge, geom.q_active,
        geom.centre, 0.0,
    )[0]


def compute_geometry(tissue, shape_tensor: str = "edge") -> Geometry:
    """All geometry of ``tissue`` for the shape tensor ``shape_tensor``.

    Inverted cells are not an error here: their areas come out negative.
    """
    geom = Geometry.empty(tissue.n_half_edges, tissue.n_cells)
    fill_geometry(tissue, geom, shape_tensor_code(shape_tensor))
    return geom


@njit(cache=True, error_model="numpy")
def _polygons_kernel(positions, he_src, he_next, cell_he, edge_vec, centre, points, offsets,
                     order):
    k = 0
    for c in range(cell_he.shape[0]):
        offsets[c] = k
        h0 = cell_he[c]
        start = k
        x = 0.0
        y = 0.0
        h = h0
        while True:
            points[k, 0] = x
            points[k, 1] = y
            order[k] = h
            x += edge_vec[h, 0]
            y += edge_vec[h, 1]
            k += 1
            h = he_next[h]
            if h == h0:
                break
        mx = 0.0
        my = 0.0
        for j in range(start, k):
            mx += points[j, 0]
            my += points[j, 1]
        mx /= k - start
        my /= k - start
        for j in range(start, k):  # place the polygon around its (wrapped) vertex mean
            points[j, 0] += centre[c, 0] - mx
            points[j, 1] += centre[c, 1] - my
    offsets[cell_he.shape[0]] = k


def cell_polygons(tissue, geom: Geometry | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every cell as an unwrapped polygon whose vertex mean lies in the box.

    Returns ``(points, offsets, order)``: cell c is ``points[offsets[c]:offsets[c + 1]]``
    (counterclockwise, units sqrt(A0)) and ``order[k]`` is the half-edge leaving point k.
    Cells crossing the periodic boundary come out whole, extending past the box edge, so
    differences of points of one cell are exact displacements (for drawing and for the
    observables that compare vertices of a cell).
    """
    geom = compute_geometry(tissue) if geom is None else geom
    n_points = int(np.count_nonzero(tissue.he_cell >= 0))
    points = np.empty((n_points, 2))
    offsets = np.empty(tissue.n_cells + 1, dtype=np.int64)
    order = np.empty(n_points, dtype=np.int64)
    _polygons_kernel(tissue.positions, tissue.he_src, tissue.he_next, tissue.cell_he,
                     geom.edge_vec, geom.centre, points, offsets, order)
    return points, offsets, order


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
