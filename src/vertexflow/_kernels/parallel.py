"""The time step of large tissues on several threads (numba ``prange``).

:func:`advance_parallel` is :func:`vertexflow._kernels.integrate.advance` with the
per-edge, per-cell and per-vertex passes spread over threads.  No pass sums anything
across threads, and every output it keeps is written by one thread:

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
* forces: the edges are split into one stretch of ``edges`` per thread
  (:func:`split_edges`), and each thread scatters the forces of its stretch to their
  ends as the one-thread scatter does (:func:`~vertexflow._kernels.forces.add_edge_forces`),
  so that every vertex whose edges all lie in one stretch sums its terms from zero in the
  order of ``edges``; at the few vertices where stretches meet (a border across the
  tissue, in memory order) two threads may add at once, and those vertices' forces are
  summed again on one thread, from zero in the same order (:func:`forces_parallel`).

So a step makes the arithmetic of the one-thread kernel
(:func:`~vertexflow._kernels.integrate.advance`) bit for bit, on any number of threads,
and a resumed run repeats an uninterrupted one.  A run takes this kernel only on more
than one thread: on one, the one-thread kernel is faster.  The kernels are compiled on
first use only, so runs of small tissues never pay for their compilation.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange, uint64

from . import forces, geometry, inline_twins, inner_kernel, kernel
from .box import box_scalars, min_image
from .forces import add_edge_forces, flip_cell_coefficients
from .geometry import _inertia_q
from .integrate import BAD_CELL, LOG_FULL, OK
from .memory import require_columns
from .t1 import (_decide_block, _entry, _scalar, require_listed_edges, short_entries,
                 t1_sweep, trials_in_place)

# numba inlines these into the parallel loops (LLVM does not inline calls there, and a
# call per edge or cell passing arrays costs more than the work); the edge's twin calls
# the twin of min_image
_INLINED = inline_twins({f.py_func.__name__: f.py_func
                         for f in (min_image, geometry.update_edge, geometry._edge_shape,
                                   forces.cell_load, forces.cell_coefficients)})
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


#: ``owner`` of a vertex whose edges lie in more than one part (:func:`split_edges`).
SHARED = -1


@kernel
def split_edges(he_src, he_twin, edges, n_parts, owner, shared):
    """Split ``edges`` into ``n_parts`` parts for :func:`forces_parallel` and find the
    vertices where parts meet; return the number of entries of ``shared``.

    Part p is the stretch ``edges[part_start(p):part_start(p + 1)]``
    (:func:`part_start`).  ``owner`` (V,) gets the part of every vertex whose edges all
    lie in one part, and :data:`SHARED` for the others; ``shared`` gets, in the order of
    ``edges``, every edge with an end at a shared vertex (:func:`list_shared_edges`).  In
    a tissue kept in memory order (``Tissue.renumber``) the parts are regions of the
    tissue and the shared vertices lie along their borders: 512 of 2·10^5 vertices at
    10^5 cells in two parts."""
    n_edges = edges.shape[0]
    for v in range(owner.shape[0]):
        owner[v] = n_parts  # no edge seen yet
    for k in range(n_edges):
        p = _part_of(k, n_edges, n_parts)
        h = edges[k]
        for end in range(2):
            v = he_src[h] if end == 0 else he_src[he_twin[h]]
            if owner[v] == n_parts:
                owner[v] = p
            elif owner[v] != p:
                owner[v] = SHARED
    return list_shared_edges(he_src, he_twin, edges, owner, shared)


@_scalar
def part_start(p, n_edges, n_parts):
    """The first entry of ``edges`` in part ``p`` of :func:`split_edges`: ceil(E p / P)."""
    return (n_edges * p + n_parts - 1) // n_parts


@_scalar
def _part_of(k, n_edges, n_parts):
    """The part of entry ``k`` of ``edges``: floor(k P / E), the p with
    ``part_start(p) <= k < part_start(p + 1)``."""
    return (k * n_parts) // n_edges


@inner_kernel
def list_shared_edges(he_src, he_twin, edges, owner, shared):
    """Write to ``shared``, in the order of ``edges``, every edge with an end at a vertex
    that ``owner`` marks :data:`SHARED`; return their number."""
    n = 0
    for k in range(edges.shape[0]):
        h = edges[k]
        if owner[he_src[h]] == SHARED or owner[he_src[he_twin[h]]] == SHARED:
            shared[n] = h
            n += 1
    return n


@kernel
def update_split(he_src, he_prev, he_twin, edges, n_parts, flipped, owner, shared, n_shared):
    """:func:`split_edges` after the flips of the half-edges ``flipped``; return the new
    number of entries of ``shared``.  A flip changes the edges of its two ends only (the
    half-edges after h in C1 and C2 change their source between them), whose parts are
    found again from their rotation cycles ``g, twin[prev[g]], ...``; the list of shared
    edges is made again only if one of them is or was shared (in half a percent of the
    flips at 10^5 cells in two parts)."""
    n_edges = edges.shape[0]
    changed = False
    for j in range(flipped.shape[0]):
        for end in range(2):  # not a tuple: flipped and he_twin may differ in dtype
            g0 = flipped[j] if end == 0 else he_twin[flipped[j]]
            part = n_parts
            g = g0
            while True:
                p = _part_of(_entry(edges, min(g, he_twin[g])), n_edges, n_parts)
                part = p if part == n_parts or part == p else SHARED
                g = he_twin[he_prev[g]]
                if g == g0:
                    break
            v = he_src[g0]
            changed = changed or owner[v] == SHARED or part == SHARED
            owner[v] = part
    if changed:
        return list_shared_edges(he_src, he_twin, edges, owner, shared)
    return n_shared


def split_memos(n_verts: int, edges: np.ndarray, n_parts: int) -> tuple:
    """The work arrays of :func:`advance_parallel` that a run keeps from kernel call to
    kernel call with the T1 memo, for a split of ``edges`` into ``n_parts`` parts (one per
    thread), which the kernel makes at its first call (:func:`split_edges`) and updates at
    every flip: ``owner`` (V,), ``shared`` (E,), ``spare`` (V, 2) zeros and ``split`` =
    (parts, whether the split is made, entries of ``shared``)."""
    if n_parts < 1:
        raise ValueError(f"n_parts = {n_parts}; the edges are split into at least one part")
    return (np.empty(n_verts, dtype=np.int32), np.empty_like(edges), np.zeros((n_verts, 2)),
            np.array([n_parts, 0, 0], dtype=np.int64))


@njit(cache=True, parallel=True, error_model="numpy")
def forces_parallel(he_src, he_tgt, he_cell, he_twin, edges, edge_vec, edge_inv, area_stress,
                    tension, n_parts, owner, shared, spare, forces, positions, dt_over_gamma,
                    strain_step):
    """From the per-cell stress coefficients (``area_stress``, ``tension``), the forces of
    :func:`~vertexflow._kernels.forces.distribute_forces` bit for bit, and every vertex
    moved by them: ``r += (dt/gamma) F``, then the affine shear ``x += strain_step * y``;
    ``forces`` (V, 2) must hold zeros, and is zeroed again as it is read.

    Each of the ``n_parts`` parts of :func:`split_edges` (``owner``) is one iteration of a
    parallel loop, which adds its edges' forces to their ends in the order of ``edges``
    (:func:`~vertexflow._kernels.forces.add_edge_forces`, the one-thread scatter): a
    vertex whose edges all lie in one part gets the scatter's sum, term by term from zero.
    At the vertices where parts meet, two parts may add at once, and what they leave is
    overwritten: the edges ``shared`` that touch those vertices are scattered again, on
    one thread, in the order of ``edges``, into ``spare`` (V, 2) zeros (which the pass
    leaves zero again), whose rows of the shared vertices are then the scatter's sums."""
    n_edges = edges.shape[0]
    for p in prange(n_parts):
        add_edge_forces(he_src, he_tgt, he_cell, he_twin,
                        edges[part_start(p, n_edges, n_parts):part_start(p + 1, n_edges, n_parts)],
                        edge_vec, edge_inv, area_stress, tension, forces)
    add_edge_forces(he_src, he_tgt, he_cell, he_twin, shared, edge_vec, edge_inv, area_stress,
                    tension, spare)
    for k in range(shared.shape[0]):
        for end in range(2):
            v = he_src[shared[k]] if end == 0 else he_tgt[shared[k]]
            if owner[v] == SHARED:
                forces[v, 0] = spare[v, 0]
                forces[v, 1] = spare[v, 1]
    for k in range(shared.shape[0]):
        for end in range(2):
            v = he_src[shared[k]] if end == 0 else he_tgt[shared[k]]
            spare[v, 0] = 0.0
            spare[v, 1] = 0.0
    for i in prange(positions.shape[0]):
        # in the loop's body, which numba compiles as a function of its own
        require_columns(forces, 2)
        require_columns(positions, 2)
        positions[i, 0] += dt_over_gamma * forces[i, 0]
        positions[i, 1] += dt_over_gamma * forces[i, 1]
        forces[i, 0] = 0.0
        forces[i, 1] = 0.0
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
                     n_logged, first_step, eligible, owner, shared, spare, split):
    """:func:`~vertexflow._kernels.integrate.advance` (same arguments, same returns, the
    same arithmetic) with the passes of this module; the thread count is numba's
    (``numba.set_num_threads``).  ``owner, shared, spare, split`` are the arrays of
    :func:`split_memos`, kept by the caller with the T1 memo ``eligible``: the edges are
    split into ``split[0]`` parts (:func:`split_edges`) here if ``split[1]`` is 0 (which
    it then sets to 1), and the split is updated at every flip."""
    capacity = log_edge.shape[0]
    area_stress = np.empty((cell_he.shape[0], 3))
    tension = np.empty(cell_he.shape[0])
    forces = np.zeros((positions.shape[0], 2))  # zeroed again by forces_parallel
    trials = trials_in_place(t1_rule, shape_code)
    decisions = np.empty(edges.shape[0] if trials else 0, dtype=np.int8)
    short = np.empty(edges.shape[0] if trials else 0, dtype=np.int64)
    n_parts = split[0]
    if trials or split[1] == 0:  # the split finds entries as the sweep does (_entry)
        require_listed_edges(edges, he_twin)
    if split[1] == 0:
        split[2] = split_edges(he_src, he_twin, edges, n_parts, owner, shared)
        split[1] = 1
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
            if n_logged > n_before:  # flips change the edges of their ends
                split[2] = update_split(he_src, he_prev, he_twin, edges, n_parts,
                                        log_edge[n_before:n_logged], owner, shared, split[2])
                # and the shapes of their four cells
                flip_cell_coefficients(area, perimeter, q_active, params, area_stress, tension,
                                       log_cells, n_before, n_logged)
            if bad >= 0:
                return k, BAD_CELL, bad, n_logged
        forces_parallel(he_src, he_tgt, he_cell, he_twin, edges, edge_vec, edge_inv,
                        area_stress, tension, n_parts, owner, shared[:split[2]], spare, forces,
                        positions, dt_over_gamma, strain_step)
        if strain_step != 0.0:
            box[2] += strain_step
        if 2 * n_logged >= capacity:
            return k + 1, LOG_FULL, -1, n_logged
    return n_steps, OK, -1, n_logged
