"""Geometry kernels: edge vectors, areas, perimeters, centres, shape tensors, polygons.

:func:`edge_vectors_kernel` takes every edge vector once as the minimum image (through
the box) of ``r[tgt] - r[src]``, and :func:`cell_shape_kernel` walks each cell's boundary,
unwrapping its vertices by summing these vectors from its first vertex, so cells crossing
the periodic boundary are handled exactly.  The shape tensors are those of docs/model.md,
"Shape tensors" (codes 0 edge, 1 vertex inertia, 2 area inertia); Q is symmetric and
traceless, so only ``(Q_xx, Q_xy)`` is stored.  The hot kernels cast indices to ``uint64``
so that numba emits no negative-index wraparound (about 40% faster on the edge pass).
"""

from __future__ import annotations

import numpy as np
from numba import uint64

from . import inner_kernel, kernel
from .box import box_scalars, min_image, wrap
from .forces import A0, BETA, K_A, K_P, P0, cell_coefficients
from .memory import EDGE_PREFETCH_DISTANCE, EDGE_PREFETCH_MIN_EDGES, prefetch, require_columns

@inner_kernel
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


@kernel
def edge_vectors_kernel(positions, he_src, he_tgt, he_twin, edges, box,
                        edge_vec, edge_len, edge_inv, short):
    """Minimum-image vector ``r[tgt] - r[src]``, length and inverse length of every edge.

    ``edges`` lists one half-edge of each edge (``h < twin[h]``); its twin gets the
    opposite vector.  One pass over edges, so each square root is taken once.  Returns
    the number of edges shorter than ``short`` (the T1 threshold; 0 counts none), so
    that the time step skips the T1 sweep when there is nothing to flip.

    In a mesh of at least ``EDGE_PREFETCH_MIN_EDGES`` edges, the lines of the twin's entries
    and of the target vertex are asked for ``EDGE_PREFETCH_DISTANCE`` edges ahead
    (:func:`~vertexflow._kernels.memory.prefetch`; no effect on the results).
    """
    n_short = 0
    last = edges.shape[0]
    prefetching = last >= EDGE_PREFETCH_MIN_EDGES
    scalars = box_scalars(box)  # held in registers (box_scalars)
    for k in range(last):
        if prefetching and k + EDGE_PREFETCH_DISTANCE < last:
            g = edges[k + EDGE_PREFETCH_DISTANCE]
            t = he_twin[g]
            prefetch(edge_vec, t)
            prefetch(edge_len, t)
            prefetch(edge_inv, t)
            prefetch(positions, he_tgt[g])
        if update_edge(positions, he_src, he_tgt, he_twin, uint64(edges[k]), scalars,
                       edge_vec, edge_len, edge_inv) < short:
            n_short += 1
    return n_short


@inner_kernel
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


@inner_kernel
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


@inner_kernel
def _centres(positions, he_src, he_next, cell_he, box, edge_vec, centre):
    """Fill ``centre`` with the vertex mean of every cell, wrapped into the box: one pass
    (a call per cell, passing six arrays, took 60 % longer)."""
    for ci in range(cell_he.shape[0]):
        c = uint64(ci)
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
        centre[c, 0], centre[c, 1] = wrap(positions[s0, 0] + mx / n, positions[s0, 1] + my / n,
                                          box)


def _cell_shape_kernel(any_shape: bool):
    """The kernel :data:`cell_shape_kernel`, or without ``any_shape``
    :data:`edge_cell_shape_kernel`, which serves the edge shape tensor only and so
    compiles none of the inertia tensors: about 0.4 s less of every cold start, whose
    default run uses the edge tensor.  ``any_shape`` is a constant of the compiled kernel.
    The edge kernel does not check ``shape_code`` (a raise in its body made the time step
    2 % slower): its callers do (:func:`~vertexflow._kernels.integrate.advance` raises
    ValueError for another tensor, :func:`vertexflow.mesh.geometry.fill_geometry` picks the
    kernel by it)."""

    @kernel
    def cell_shape_kernel(positions, he_src, he_next, cell_he, box, shape_code, with_centre,
                          edge_vec, edge_len, edge_inv, area, perimeter, q_edge, q_active,
                          centre):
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
        require_columns(positions, 2)
        require_columns(edge_vec, 2)
        require_columns(q_edge, 2)
        require_columns(q_active, 2)
        require_columns(centre, 2)
        n_cells = cell_he.shape[0]
        bad = -1
        for ci in range(n_cells):
            c = uint64(ci)
            if not _edge_shape(he_next, cell_he, edge_vec, edge_len, edge_inv, area, perimeter,
                               q_edge, c) and bad < 0:
                bad = ci
        if with_centre:
            _centres(positions, he_src, he_next, cell_he, box, edge_vec, centre)
        # any_shape a constant: edge_cell_shape_kernel compiles no inertia tensor
        if any_shape and shape_code != 0:
            for ci in range(n_cells):
                c = uint64(ci)
                q_active[c, 0], q_active[c, 1] = _inertia_q(
                    edge_vec, he_next, uint64(cell_he[c]), shape_code, area[c])
        else:
            for ci in range(n_cells):  # a loop: a slice assignment costs seconds of compilation
                q_active[ci, 0] = q_edge[ci, 0]
                q_active[ci, 1] = q_edge[ci, 1]
        return bad

    return cell_shape_kernel


#: The cell pass of every shape tensor.
cell_shape_kernel = _cell_shape_kernel(True)

#: :data:`cell_shape_kernel` for the edge shape tensor only (``shape_code`` 0, unchecked):
#: the cell pass of the default kernels.
edge_cell_shape_kernel = _cell_shape_kernel(False)


def _geometry_kernel(any_shape: bool):
    """The kernel :data:`geometry_kernel`, or without ``any_shape``
    :data:`edge_geometry_kernel` (the cell pass :data:`edge_cell_shape_kernel`).  The
    closure holds the flag only, not the kernel it calls: numba keys a closure's cache on
    a pickle of its cells.  The time step calls this kernel rather than the two passes: with
    the passes called from its own loop the step at 1000 cells ran 2.5-5 % slower
    (``benchmarks/versus.py``, the same bits), so the wrapper stays."""

    @kernel
    def geometry_kernel(positions, he_src, he_tgt, he_next, he_twin, cell_he, edges, box,
                        shape_code, with_centre, edge_vec, edge_len, edge_inv, area, perimeter,
                        q_edge, q_active, centre, short):
        """:func:`edge_vectors_kernel` then the cell pass (:data:`cell_shape_kernel`).

        Returns ``(bad, n_short)``: the first bad cell or -1, and the number of edges
        shorter than ``short``."""
        n_short = edge_vectors_kernel(positions, he_src, he_tgt, he_twin, edges, box, edge_vec,
                                      edge_len, edge_inv, short)
        if any_shape:  # a constant
            bad = cell_shape_kernel(positions, he_src, he_next, cell_he, box, shape_code,
                                    with_centre, edge_vec, edge_len, edge_inv, area, perimeter,
                                    q_edge, q_active, centre)
        else:
            bad = edge_cell_shape_kernel(positions, he_src, he_next, cell_he, box, shape_code,
                                         with_centre, edge_vec, edge_len, edge_inv, area,
                                         perimeter, q_edge, q_active, centre)
        return bad, n_short

    return geometry_kernel


#: The geometry of every shape tensor.
geometry_kernel = _geometry_kernel(True)

#: :data:`geometry_kernel` for the edge shape tensor only (``shape_code`` 0, unchecked): the
#: geometry of the default kernels and of every Python call with the edge tensor.
edge_geometry_kernel = _geometry_kernel(False)


@inner_kernel
def edge_geometry_loads_kernel(positions, he_src, he_tgt, he_next, he_twin, cell_he, edges, box,
                               edge_vec, edge_len, edge_inv, area, perimeter, q_edge, q_active,
                               short, params, area_stress, tension):
    """:data:`edge_geometry_kernel` without centres, with the stress coefficients of
    :func:`~vertexflow._kernels.forces.model_cell_coefficients` filled in the same pass
    over the cells as their shapes, for the edge shape tensor: the geometry of the
    one-thread time step of tissues larger than the caches
    (:data:`~vertexflow._kernels.memory.CELL_LOADS_MIN_CELLS`), where each pass streams
    the cells from memory.  The same values bit for bit.  Returns ``(bad, n_short)``."""
    n_short = edge_vectors_kernel(positions, he_src, he_tgt, he_twin, edges, box, edge_vec,
                                  edge_len, edge_inv, short)
    require_columns(edge_vec, 2)
    require_columns(q_edge, 2)
    require_columns(q_active, 2)
    require_columns(area_stress, 3)
    # a tuple, which stays in registers (LLVM reloads an array's entries after every store)
    model = (params[K_A], params[A0], params[K_P], params[P0], params[BETA])
    bad = -1
    for ci in range(cell_he.shape[0]):
        c = uint64(ci)
        if not _edge_shape(he_next, cell_he, edge_vec, edge_len, edge_inv, area, perimeter,
                           q_edge, c) and bad < 0:
            bad = ci
        q_active[c, 0] = q_edge[c, 0]
        q_active[c, 1] = q_edge[c, 1]
        cell_coefficients(area, perimeter, q_active, model, area_stress, tension, c)
    return bad, n_short


@kernel
def _polygons_kernel(positions, he_src, he_next, cell_he, edge_vec, centre, points, offsets,
                     order):
    require_columns(edge_vec, 2)
    require_columns(centre, 2)
    require_columns(points, 2)
    k = 0
    for ci in range(cell_he.shape[0]):
        c = uint64(ci)
        offsets[c] = k
        h0 = uint64(cell_he[c])
        start = k
        x = 0.0
        y = 0.0
        mx = 0.0
        my = 0.0
        h = h0
        while True:
            points[k, 0] = x
            points[k, 1] = y
            mx += x
            my += y
            order[k] = h
            x += edge_vec[h, 0]
            y += edge_vec[h, 1]
            k += 1
            h = uint64(he_next[h])
            if h == h0:
                break
        mx /= k - start
        my /= k - start
        shift_x = centre[c, 0] - mx  # place the polygon around its (wrapped) vertex mean
        shift_y = centre[c, 1] - my
        for j in range(start, k):
            points[j, 0] += shift_x
            points[j, 1] += shift_y
    offsets[cell_he.shape[0]] = k
