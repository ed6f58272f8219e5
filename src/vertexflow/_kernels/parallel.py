"""The time step of large tissues on several threads (numba ``prange``).

:func:`advance_parallel` is :func:`vertexflow._kernels.integrate.advance` with the
per-edge, per-cell and per-vertex passes spread over threads.  Every pass writes each
output from one thread only and sums nothing across threads:

* edge vectors: one edge (and its twin) per iteration; the count of short edges is an
  integer reduction, exact in any order;
* cell shapes and the per-cell stress coefficients: one cell per iteration; the first bad
  cell is a ``min`` reduction, exact in any order;
* the T1 sweep stays serial, but the in-place trials of its candidates (nearly all of
  its work in the rhombile and fluid regimes, where hundreds of collapsed edges are
  tested every step and few flip) are evaluated beforehand on threads, a chunk of
  candidates at a time in a vectorized loop (:func:`trial_decisions_parallel`); the sweep
  uses them wherever no flip has changed the candidate's cells, so it makes the same
  flips as the serial one, bit for bit;
* forces are *gathered*: every vertex sums the forces of the edges around it, from zero
  and in the order in which the serial scatter
  (:func:`~vertexflow._kernels.forces.distribute_forces`, which would race on threads)
  adds them to it, that of their edges in ``edges`` (a table of every vertex's outgoing
  half-edges in that order, updated at the two vertices of every flip).

So a step makes the arithmetic of the one-thread kernel
(:func:`~vertexflow._kernels.integrate.advance`) bit for bit, on any number of threads,
and a resumed run repeats an uninterrupted one.  A run takes this kernel only on more
than one thread: on one, its extra pass over the half-edges (the forces of every edge on
its ends, stored to be gathered) makes it 8-22 % slower than the scatter at 10^4-10^5
cells.  The kernels are compiled on first use only, so runs of small tissues never pay
for their compilation.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange, uint64

from . import forces, geometry, inline_twins, kernel
from .box import box_scalars, min_image
from .forces import edge_force
from .geometry import _inertia_q
from .integrate import BAD_CELL, LOG_FULL, OK
from .memory import require_columns
from .t1 import (_decide_block, require_listed_edges, short_entries, t1_sweep,
                 trials_in_place)

# numba inlines these into the parallel loops (LLVM does not inline calls there, and a
# call per edge or cell passing arrays costs more than the work); the edge's twin calls
# the twin of min_image
_INLINED = inline_twins({f.py_func.__name__: f.py_func
                         for f in (min_image, geometry.update_edge, geometry._edge_shape,
                                   forces.cell_coefficients)})
_update_edge = _INLINED["update_edge"]
_edge_shape_inline = _INLINED["_edge_shape"]
_cell_coefficients = _INLINED["cell_coefficients"]


@njit(cache=True, parallel=True, error_model="numpy")
def geometry_parallel(positions, he_src, he_tgt, he_next, he_twin, cell_he, edges, box,
                      shape_code, edge_vec, edge_len, edge_inv, area, perimeter, q_edge,
                      q_active, centre, short, params, area_stress, tension):
    """:func:`~vertexflow._kernels.geometry.geometry_kernel` without centres, on threads,
    and the per-cell stress coefficients of
    :func:`~vertexflow._kernels.forces.model_cell_coefficients` in the same pass over the
    cells (the T1 sweep's flips change those of their cells, which the time step then
    recomputes).  Returns ``(bad, n_short)``."""
    n_short = 0
    scalars = box_scalars(box)  # held in registers (box_scalars)
    for k in prange(edges.shape[0]):
        if _update_edge(positions, he_src, he_tgt, he_twin, uint64(edges[k]), scalars, edge_vec,
                       edge_len, edge_inv) < short:
            n_short += 1
    n_cells = cell_he.shape[0]
    bad = n_cells
    for c in prange(n_cells):  # one pass: each parallel loop costs a fork and a join
        # in the loop's body, which numba compiles as a function of its own (9 % faster)
        require_columns(edge_vec, 2)
        require_columns(q_edge, 2)
        require_columns(q_active, 2)
        require_columns(area_stress, 3)
        if not _edge_shape_inline(he_next, cell_he, edge_vec, edge_len, edge_inv, area,
                                  perimeter, q_edge, uint64(c)):
            bad = min(bad, c)
        if shape_code == 0:
            q_active[c, 0] = q_edge[c, 0]
            q_active[c, 1] = q_edge[c, 1]
        else:
            q_active[c, 0], q_active[c, 1] = _inertia_q(edge_vec, he_next, uint64(cell_he[c]),
                                                        shape_code, area[c])
        _cell_coefficients(area, perimeter, q_active, params, area_stress, tension, c)
    return (bad if bad < n_cells else -1), n_short


@kernel
def outgoing_half_edges(he_src, he_twin, edges, vert_start, vert_out):
    """The half-edges leaving every vertex, in the order in which
    :func:`~vertexflow._kernels.forces.distribute_forces` adds their forces to it.

    Fills ``vert_start`` (V + 1,) and ``vert_out`` (H,): the half-edges leaving vertex i
    are ``vert_out[vert_start[i]:vert_start[i + 1]]``, in the order of their edges in
    ``edges``, which is ascending (:attr:`~vertexflow.mesh.Tissue.edges`; an edge ``e``
    adds to its source with ``e`` and to its target with ``twin[e]``).  T1 flips keep
    every vertex's number of edges, so only the lists of the flipped edges' ends change
    (:func:`update_outgoing`)."""
    n_v = vert_start.shape[0] - 1
    for i in range(n_v + 1):
        vert_start[i] = 0
    for h in range(he_src.shape[0]):
        vert_start[he_src[h] + 1] += 1
    for i in range(n_v):
        vert_start[i + 1] += vert_start[i]
    filled = vert_start[:n_v].copy()
    for k in range(edges.shape[0]):
        e = edges[k]
        t = he_twin[e]
        vert_out[filled[he_src[e]]] = e
        filled[he_src[e]] += 1
        vert_out[filled[he_src[t]]] = t
        filled[he_src[t]] += 1


@kernel
def update_outgoing(he_src, he_prev, he_twin, flipped, vert_start, vert_out):
    """:func:`outgoing_half_edges` after the flips of the half-edges ``flipped``, for the
    only vertices whose outgoing half-edges a flip changes: its two ends (the half-edges
    after h in C1 and C2 change their source between them).  The half-edges leaving a
    vertex are its rotation cycle ``g, twin[prev[g]], ...``; each list is sorted by the
    position of its edges in ``edges``, that is by ``min(g, twin[g])``."""
    for j in range(flipped.shape[0]):
        for end in range(2):  # not a tuple: flipped and he_twin may differ in dtype
            g0 = flipped[j] if end == 0 else he_twin[flipped[j]]
            first = vert_start[he_src[g0]]
            n = 0
            g = g0
            while True:
                vert_out[first + n] = g
                n += 1
                g = he_twin[he_prev[g]]
                if g == g0:
                    break
            for a in range(first + 1, first + n):  # insertion sort: a handful of entries
                g = vert_out[a]
                key = min(g, he_twin[g])
                b = a
                while b > first and min(vert_out[b - 1], he_twin[vert_out[b - 1]]) > key:
                    vert_out[b] = vert_out[b - 1]
                    b -= 1
                vert_out[b] = g


@njit(cache=True, parallel=True, error_model="numpy")
def forces_parallel(he_cell, he_twin, edges, edge_vec, edge_inv, vert_start, vert_out,
                    area_stress, tension, pull, positions, dt_over_gamma, strain_step):
    """From the per-cell stress coefficients (``area_stress``, ``tension``), the force of
    every edge on its two ends, then the force on every vertex gathered from its edges
    (the forces of :func:`~vertexflow._kernels.forces.distribute_forces` bit for bit) and
    the vertex moved by them: ``r += (dt/gamma) F``, then the affine shear
    ``x += strain_step * y`` (in the gather's loop, to save a fork and join of the threads;
    the forces themselves are not stored).

    ``pull`` (H, 2) is a work array: ``pull[g]`` is the force of the edge of g on the
    source of g, evaluated as the scatter does (on the edge's half-edge in ``edges``, by
    :func:`~vertexflow._kernels.forces.edge_force`), so each term has the scatter's bits;
    every vertex sums them from zero in the scatter's order, that of
    ``vert_start, vert_out`` (:func:`outgoing_half_edges`).
    """
    for k in prange(edges.shape[0]):
        # in the loop's body, which numba compiles as a function of its own (9 % faster)
        require_columns(edge_vec, 2)
        require_columns(area_stress, 3)
        require_columns(pull, 2)
        h = uint64(edges[k])
        t = uint64(he_twin[h])
        # the load of the scatter: Sigma_1 - Sigma_2 and T_1 + T_2 (a missing cell: zero)
        c1 = he_cell[h]
        c2 = he_cell[t]
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        tt = 0.0
        if c1 >= 0:
            sxx = area_stress[c1, 0]
            sxy = area_stress[c1, 1]
            syy = area_stress[c1, 2]
            tt = tension[c1]
        if c2 >= 0:
            sxx -= area_stress[c2, 0]
            sxy -= area_stress[c2, 1]
            syy -= area_stress[c2, 2]
            tt += tension[c2]
        ax, ay, tx, ty = edge_force(sxx, sxy, syy, tt, edge_vec[h, 0], edge_vec[h, 1], edge_inv[h])
        pull[h, 0] = ax + tx
        pull[h, 1] = ay + ty
        pull[t, 0] = ax - tx
        pull[t, 1] = ay - ty
    for i in prange(positions.shape[0]):
        require_columns(pull, 2)
        fx = 0.0
        fy = 0.0
        for a in range(vert_start[i], vert_start[i + 1]):
            g = uint64(vert_out[a])
            fx += pull[g, 0]
            fy += pull[g, 1]
        positions[i, 0] += dt_over_gamma * fx
        positions[i, 1] += dt_over_gamma * fy
        if strain_step != 0.0:
            positions[i, 0] += strain_step * positions[i, 1]


#: Entries of ``edges`` per block of the listing of the short edges in
#: :func:`trial_decisions_parallel`.
SHORT_BLOCK = 8192

#: Short edges per block of the trials of :func:`trial_decisions_parallel` (a few chunks of
#: trials; the 4096 edges of a block of the fifth session held about 700 in the rhombile
#: regime).
TRIAL_BLOCK = 512


@njit(cache=True, parallel=True, error_model="numpy")
def trial_decisions_parallel(he_cell, he_next, he_prev, he_twin, edges, eligible, rule,
                             threshold, new_length, params, edge_vec, edge_len, edge_inv, area,
                             perimeter, q_edge, decisions, short):
    """:func:`~vertexflow._kernels.t1.trial_decisions` (same arguments, same return) on
    threads.  Every block of :data:`SHORT_BLOCK` entries lists its short edges
    (:func:`~vertexflow._kernels.t1.short_entries`) in its own stretch of ``short``, which
    one serial pass then moves to the front in order (listing on one thread made the
    threaded step at 10^5 cells 2-3 % slower); then one block of :data:`TRIAL_BLOCK` short
    edges is decided per iteration.  Every decision and every entry of the eligibility memo
    is written by the iteration of its edge, so the result does not depend on the blocks
    or threads."""
    n_lists = (edges.shape[0] + SHORT_BLOCK - 1) // SHORT_BLOCK
    counts = np.empty(n_lists, dtype=np.int64)
    for b in prange(n_lists):
        lo = b * SHORT_BLOCK
        hi = min(lo + SHORT_BLOCK, edges.shape[0])
        counts[b] = short_entries(edges[lo:hi], edge_len, threshold, decisions[lo:hi],
                                  short[lo:hi])
    n = 0
    for b in range(n_lists):  # to the front: every entry moves down or stays
        lo = b * SHORT_BLOCK
        for i in range(counts[b]):
            short[n] = short[lo + i] + lo
            n += 1
    n_blocks = (n + TRIAL_BLOCK - 1) // TRIAL_BLOCK
    for b in prange(n_blocks):
        _decide_block(he_cell, he_next, he_prev, he_twin, edges, eligible, rule, new_length,
                      params, edge_vec, edge_len, edge_inv, area, perimeter, q_edge, decisions,
                      short, b * TRIAL_BLOCK, min((b + 1) * TRIAL_BLOCK, n))
    return n


@kernel
def advance_parallel(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin, cell_he,
                     edges, box, params, shape_code, dt_over_gamma, strain_step, n_steps,
                     t1_rule, t1_threshold, t1_new_length, edge_vec, edge_len, edge_inv, area,
                     perimeter, q_edge, q_active, centre, log_edge, log_cells, log_xy, log_step,
                     n_logged, first_step, eligible, vert_start, vert_out, table_ready):
    """:func:`~vertexflow._kernels.integrate.advance` (same arguments, same returns, the
    same arithmetic) with the passes of this module; the thread count is numba's
    (``numba.set_num_threads``).  ``vert_start, vert_out`` is the table of
    :func:`outgoing_half_edges`, kept by the caller with the T1 memo ``eligible``: built
    here if ``table_ready[0]`` is 0 (which it then sets to 1), and updated at every flip."""
    capacity = log_edge.shape[0]
    area_stress = np.empty((cell_he.shape[0], 3))
    tension = np.empty(cell_he.shape[0])
    pull = np.empty((he_src.shape[0], 2))
    trials = trials_in_place(t1_rule, shape_code)
    decisions = np.empty(edges.shape[0] if trials else 0, dtype=np.int8)
    short = np.empty(edges.shape[0] if trials else 0, dtype=np.int64)
    if trials:
        require_listed_edges(edges, he_twin)
    if table_ready[0] == 0:
        outgoing_half_edges(he_src, he_twin, edges, vert_start, vert_out)
        table_ready[0] = 1
    for k in range(n_steps):
        bad, n_short = geometry_parallel(positions, he_src, he_tgt, he_next, he_twin, cell_he,
                                         edges, box, shape_code, edge_vec, edge_len, edge_inv,
                                         area, perimeter, q_edge, q_active, centre, t1_threshold,
                                         params, area_stress, tension)
        if bad >= 0:
            return k, BAD_CELL, bad, n_logged
        if n_short > 0:
            n_before = n_logged
            n_listed = 0  # short entries the sweep visits (without decisions: every entry)
            if trials:  # else no decisions: the sweep tests every short edge itself
                n_listed = trial_decisions_parallel(he_cell, he_next, he_prev, he_twin, edges,
                                                    eligible, t1_rule, t1_threshold,
                                                    t1_new_length, params, edge_vec, edge_len,
                                                    edge_inv, area, perimeter, q_edge,
                                                    decisions, short)
            n_logged, bad = t1_sweep(positions, he_src, he_tgt, he_cell, he_next, he_prev,
                                     he_twin, cell_he, edges, eligible, box, t1_rule,
                                     t1_threshold, t1_new_length, params, shape_code, edge_vec,
                                     edge_len, edge_inv, area, perimeter, q_edge, q_active,
                                     log_edge, log_cells, log_xy, log_step, n_logged,
                                     first_step + k, decisions, short[:n_listed])
            if n_logged > n_before:  # flips change which half-edges leave their vertices
                update_outgoing(he_src, he_prev, he_twin, log_edge[n_before:n_logged],
                                vert_start, vert_out)
                for j in range(n_before, n_logged):  # and the shapes of their four cells
                    for i in range(4):
                        _cell_coefficients(area, perimeter, q_active, params, area_stress,
                                           tension, log_cells[j, i])
            if bad >= 0:
                return k, BAD_CELL, bad, n_logged
        forces_parallel(he_cell, he_twin, edges, edge_vec, edge_inv, vert_start, vert_out,
                        area_stress, tension, pull, positions, dt_over_gamma, strain_step)
        if strain_step != 0.0:
            box[2] += strain_step
        if 2 * n_logged >= capacity:
            return k + 1, LOG_FULL, -1, n_logged
    return n_steps, OK, -1, n_logged
