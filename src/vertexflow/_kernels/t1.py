"""T1 kernels: eligibility, the flip itself, and the sweep that applies a T1 rule
(docs/model.md, "T1 transitions"; the rules are described in
:mod:`vertexflow.physics.t1`)."""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

from . import inline_twins, inner_kernel, kernel
from .box import box_scalars, wrap
from .forces import A0, BETA, K_A, K_P, P0, cell_load, edge_force
from .geometry import _edge_shape, _inertia_q, update_edge
from .memory import TRIAL_PREFETCH_DISTANCE, PREFETCH_MIN_EDGES, prefetch, require_columns

#: Decorator of the small helpers that index arrays for a trial: numba inlines them.
_scalar = njit(cache=True, inline="always", error_model="numpy")

#: The trial's arithmetic (name -> Python function), registered by :func:`_trial_math`,
#: with the force rule it shares with the force pass.
_TRIAL_MATH = {f.py_func.__name__: f.py_func for f in (cell_load, edge_force)}


def _trial_math(function):
    """Register ``function`` as part of the trial's arithmetic and compile it as a kernel
    of its own (:func:`~vertexflow._kernels.inner_kernel`), as the sweep's one-by-one
    trials call it; :data:`_INLINED` holds its twin for :func:`decide_trials`."""
    _TRIAL_MATH[function.__name__] = function
    return inner_kernel(function)

#: Columns of the flip log kept by the kernels: half-edge, four cells, midpoint x, y.
LOG_CELLS = 4

#: Integer codes of the T1 rules (names in :data:`vertexflow.physics.t1.T1_RULES`).
FIXED, DOUBLE, LENGTHENING, ENERGY = range(4)


@inner_kernel
def _rotate(he_twin, he_prev, h):
    """The next half-edge leaving the source of ``h``, turning clockwise."""
    return he_twin[he_prev[h]]


@inner_kernel
def _is_three_fold(he_twin, he_prev, h):
    g1 = _rotate(he_twin, he_prev, h)
    if g1 == h:
        return False
    g2 = _rotate(he_twin, he_prev, g1)
    if g2 == h:
        return False
    return _rotate(he_twin, he_prev, g2) == h


@inner_kernel
def _n_sides(he_next, h):
    n = 1
    g = he_next[h]
    while g != h:
        n += 1
        g = he_next[g]
    return n


@inner_kernel
def _smallest_in_cycle(he_next, h):
    """The smallest half-edge index of the ``next``-cycle through ``h``."""
    best = h
    g = he_next[h]
    while g != h:
        if g < best:
            best = g
        g = he_next[g]
    return best


# numba-inlined, unlike the topology helpers above (compiled once, inlined by LLVM): it is
# four loads, cheap to type again at its few call sites, which include the gathers of the
# threaded trials; Python calls it too (vertexflow.physics.t1)
@njit(cache=True, inline="always", error_model="numpy")
def t1_cells(he_cell, he_next, he_prev, he_twin, h):
    """The cells (C1, C2, C3, C4) of a flip of ``h``: C1, C2 lose the edge, C3, C4 gain it."""
    t = he_twin[h]
    return (he_cell[h], he_cell[t], he_cell[he_twin[he_prev[h]]], he_cell[he_twin[he_next[h]]])


@kernel
def can_flip(he_cell, he_next, he_prev, he_twin, h):
    """Whether the edge of half-edge ``h`` may be flipped (see the module docstring)."""
    c1, c2, c3, c4 = t1_cells(he_cell, he_next, he_prev, he_twin, h)
    if c1 < 0 or c2 < 0 or c3 < 0 or c4 < 0:
        return False
    if c1 == c2 or c1 == c3 or c1 == c4 or c2 == c3 or c2 == c4 or c3 == c4:
        return False
    t = he_twin[h]
    if not (_is_three_fold(he_twin, he_prev, h) and _is_three_fold(he_twin, he_prev, t)):
        return False
    return _n_sides(he_next, h) > 3 and _n_sides(he_next, t) > 3


@_trial_math
def _flip_frame(e, e_xa, e_bz, e_wb, e_ay, length, inv):
    """The unit vector ``(px, py)`` along which a flip of the edge a -> b places vertex a
    (b goes the other way), and the six points x, z, w, y, a, b as offsets ``(dx, dy)``
    from the edge midpoint, from the vectors of the edge (``e``, its length and inverse
    length) and of the edges x -> a, b -> z, w -> b and a -> y (the half-edges before and
    after h in C1 and its twin in C2).  Returns ``(px, py, x, z, w, y, a, b)``.

    ``p`` is the edge turned by +90 degrees, i.e. towards C1, checked against the side of
    C1 seen from the neighbours, ``(x + z) - (y + w)``.  Everything follows from the
    stored edge vectors (the minimum images of the geometry pass), so the frame takes no
    square root, division or periodic image (but for an edge of zero length, whose
    direction is that of the side): a = -e/2, b = e/2, x = a - e(x -> a),
    z = b + e(b -> z), w = b - e(w -> b), y = a + e(a -> y)."""
    hx = 0.5 * e[0]
    hy = 0.5 * e[1]
    x = (-hx - e_xa[0], -hy - e_xa[1])
    z = (hx + e_bz[0], hy + e_bz[1])
    w = (hx - e_wb[0], hy - e_wb[1])
    y = (-hx + e_ay[0], -hy + e_ay[1])
    sx = (x[0] + z[0]) - (y[0] + w[0])
    sy = (x[1] + z[1]) - (y[1] + w[1])
    if length > 0.0:
        px = -e[1] * inv
        py = e[0] * inv
        if px * sx + py * sy < 0.0:  # the edge has turned through zero length
            px = -px
            py = -py
    else:
        norm = np.sqrt(sx * sx + sy * sy)
        px = sx / norm
        py = sy / norm
    return px, py, x, z, w, y, (-hx, -hy), (hx, hy)


@inner_kernel
def _vector(edge_vec, g):
    return edge_vec[g, 0], edge_vec[g, 1]


@inner_kernel
def _frame_of(edge_vec, edge_len, edge_inv, h, p1, n1, p2, n2):
    """:func:`_flip_frame` of the edge ``h`` from the stored vectors of h and of the
    half-edges ``p1, n1, p2, n2`` before and after it in C1 and its twin in C2 (the loads
    that :func:`_trial_loads` reads for a trial).  Every load comes first: numba leaves
    reference counting in inlined code that indexes an array inside a branch."""
    e = _vector(edge_vec, h)
    e_xa = _vector(edge_vec, p1)
    e_bz = _vector(edge_vec, n1)
    e_wb = _vector(edge_vec, p2)
    e_ay = _vector(edge_vec, n2)
    return _flip_frame(e, e_xa, e_bz, e_wb, e_ay, edge_len[h], edge_inv[h])


@kernel
def flip_edge(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin, cell_he,
              box, edge_vec, edge_len, edge_inv, h, new_length):
    """Flip the edge of half-edge ``h`` (no eligibility check: see :func:`can_flip`).

    The edge is rotated by +90 degrees about its midpoint (vertex a moves towards C1,
    :func:`_flip_frame`) and given length ``new_length``; both vertices are wrapped into
    the box.  ``edge_vec``, ``edge_len`` and ``edge_inv`` must be current for h and the
    four edges at its ends (they are read, not updated).  Returns the midpoint ``(x, y)``.
    """
    t = he_twin[h]
    a = he_src[h]
    b = he_tgt[h]
    c1 = he_cell[h]
    c2 = he_cell[t]
    p1 = he_prev[h]
    n1 = he_next[h]
    p2 = he_prev[t]
    n2 = he_next[t]
    u = he_twin[n2]  # y -> a, in C3
    v = he_twin[p1]  # a -> x, in C3
    s = he_twin[n1]  # z -> b, in C4
    w = he_twin[p2]  # b -> w, in C4
    c3 = he_cell[v]
    c4 = he_cell[s]
    # geometry: rotate the edge about its midpoint, vertex a towards C1
    px, py = _frame_of(edge_vec, edge_len, edge_inv, h, p1, n1, p2, n2)[:2]
    mx = positions[a, 0] + 0.5 * edge_vec[h, 0]
    my = positions[a, 1] + 0.5 * edge_vec[h, 1]
    half = 0.5 * new_length
    positions[a, 0], positions[a, 1] = wrap(mx + half * px, my + half * py, box)
    positions[b, 0], positions[b, 1] = wrap(mx - half * px, my - half * py, box)
    mx, my = wrap(mx, my, box)
    # C1 and C2 lose the edge
    he_next[p1] = n1
    he_prev[n1] = p1
    he_next[p2] = n2
    he_prev[n2] = p2
    # n2 now leaves b (b -> y), n1 now leaves a (a -> z)
    he_src[n2] = b
    he_tgt[u] = b
    he_src[n1] = a
    he_tgt[s] = a
    # C3 gains t (b -> a) between u and v; C4 gains h (a -> b) between s and w
    he_next[u] = t
    he_prev[t] = u
    he_next[t] = v
    he_prev[v] = t
    he_cell[t] = c3
    he_next[s] = h
    he_prev[h] = s
    he_next[h] = w
    he_prev[w] = h
    he_cell[h] = c4
    # keep cell_he canonical (the smallest half-edge of each cell), so that a tissue
    # rebuilt from stored arrays walks its cells in the same order (bitwise resumes)
    cell_he[c1] = _smallest_in_cycle(he_next, n1)
    cell_he[c2] = _smallest_in_cycle(he_next, n2)
    cell_he[c3] = _smallest_in_cycle(he_next, t)
    cell_he[c4] = _smallest_in_cycle(he_next, h)
    return mx, my


#: ``decisions`` of a :func:`t1_sweep` called from Python with no trial decided beforehand
#: (kernels allocate their own empty array).
NO_DECISIONS = np.zeros(0, dtype=np.int8)

#: ``short`` of such a :func:`t1_sweep`.
NO_SHORT = np.zeros(0, dtype=np.int64)

#: Entries of the ``decisions`` of :func:`t1_sweep`: a trial decided to keep the flip or
#: to reject it, no trial was made, or the edge was found no candidate (not short, or not
#: eligible).
KEEP, REJECT, UNDECIDED, NOT_CANDIDATE = 1, 0, -1, -2

#: States of the eligibility memo of :func:`t1_sweep`.
UNKNOWN, ELIGIBLE, INELIGIBLE = 0, 1, 2


@_scalar
def trials_in_place(rule, shape_code):
    """Whether the T1 ``rule`` tests a flip without making it (:func:`_keeps_flip`):
    the lengthening and energy rules with the edge shape tensor (code 0).  These trials
    are the ones that can be decided beforehand, a chunk at a time (:func:`trial_decisions`);
    call ``trials_in_place.py_func`` from Python."""
    return (rule == LENGTHENING or rule == ENERGY) and shape_code == 0


@_scalar
def _entry(edges, h):
    """The index of ``h`` in ``edges`` (ascending), or -1 if it is not there: ``h // 2``
    in the pair order of renumbered tissues (:mod:`~vertexflow._kernels.order`, where
    ``edges`` is 0, 2, 4, ...), else a binary search."""
    guess = h >> 1
    if guess < edges.shape[0] and edges[guess] == h:
        return guess
    lo = 0
    hi = edges.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if edges[mid] < h:
            lo = mid + 1
        else:
            hi = mid
    return lo if lo < edges.shape[0] and edges[lo] == h else -1


@inner_kernel
def require_listed_edges(edges, he_twin):
    """Raise ``ValueError`` unless ``edges`` is ascending and lists each edge as its
    half-edge ``h < twin[h]``, as :attr:`~vertexflow.mesh.Tissue.edges` does: a sweep with
    decisions (:func:`t1_sweep`) finds entries by a binary search (:func:`_entry`)."""
    for k in range(edges.shape[0]):
        h = edges[k]
        if he_twin[h] <= h or (k > 0 and edges[k - 1] >= h):
            raise ValueError("edges must be ascending, each edge as its half-edge h < twin[h] "
                             "(Tissue.edges)")


@inner_kernel
def _forget_eligibility(he_next, he_twin, cell_he, cells, eligible):
    """Mark unknown the eligibility of every edge of the four ``cells`` of a flip just made.

    A flip changes the sides of C1..C4 and the ``prev``/``next`` links and cells around
    its two vertices, whose edges all belong to C1..C4; vertex degrees do not change.  So
    :func:`can_flip` can change only for edges of these cells (both half-edges)."""
    for k in range(4):
        h0 = cell_he[cells[k]]
        g = h0
        while True:
            eligible[g] = UNKNOWN
            eligible[he_twin[g]] = UNKNOWN
            g = he_next[g]
            if g == h0:
                break


@inner_kernel
def _forget_decisions(he_next, he_prev, he_twin, cell_he, cells, local, k, edges, decisions,
                      short, edge_len, threshold):
    """For a sweep with decisions (:func:`t1_sweep`), which visits the entries of
    ``short`` only: forget the decisions the flip of the entry ``k`` of ``edges`` just made
    (of the four ``cells``; its half-edges ``local``, :func:`_local_half_edges`) has made
    stale, and return the entry the sweep must visit besides (-1 for none, -2 for more
    than one).

    * The decision of every short edge with an end at a vertex of the four cells is
      marked ``UNDECIDED``.  A trial reads the edge's four cells C1..C4 (the two beside it
      and one more at each end, since both ends of an eligible edge are three-fold), its
      own vector and those of the edges at its ends; an edge whose four cells include one
      of the flip's has an end at a vertex of that cell, and so does every edge whose
      vector or links the flip changed (the five at its two vertices) or whose eligibility
      it may change (an edge of the four cells, :func:`_forget_eligibility`).  The sweep
      tests an edge's length before it uses its decision, so the decision of an edge that
      is not short now is never used (a fifth of the edges are short in the rhombile
      regime: so many fewer binary searches).
    * The flip lengthens or shortens only the four other edges at its two vertices
      (``local[2:6]``).  One that is now shorter than ``threshold``, comes after ``k``
      and is not in ``short`` (ascending entries) is the entry returned.  (In default
      runs at 1000 and 10^4 cells, 0.3-9 % of the flips make one: the flip moves its
      vertices by about the T1 threshold, and the edges beside a collapsed one are mostly
      collapsed too, or much longer.)

    ``edges`` (ascending, each edge as its half-edge ``h < twin[h]``) gives the entry of
    an edge (:func:`_entry`)."""
    for c in range(4):
        h0 = cell_he[cells[c]]
        g = h0
        while True:
            s = g  # every short edge leaving the source of g
            while True:
                if edge_len[s] < threshold:
                    e = _entry(edges, min(s, he_twin[s]))
                    if e >= 0:
                        decisions[e] = UNDECIDED
                s = he_twin[he_prev[s]]
                if s == g:
                    break
            g = he_next[g]
            if g == h0:
                break
    found = -1
    for i in range(2, 6):
        g = local[i]
        if edge_len[g] < threshold:
            e = _entry(edges, min(g, he_twin[g]))
            if e > k and _entry(short, e) < 0:
                if found >= 0 and found != e:
                    return -2
                found = e
    return found


#: Half-edges whose connectivity a flip of ``h`` changes (see :func:`_local_half_edges`).
N_LOCAL = 10


@inner_kernel
def _local_half_edges(he_next, he_prev, he_twin, h, out):
    """Fill ``out`` (N_LOCAL,) with every half-edge whose src, tgt, cell, next or prev a
    flip of ``h`` may change: h, its twin, their neighbours in C1 and C2 and the twins
    of those."""
    t = he_twin[h]
    out[0] = h
    out[1] = t
    out[2] = he_prev[h]
    out[3] = he_next[h]
    out[4] = he_prev[t]
    out[5] = he_next[t]
    out[6] = he_twin[out[2]]
    out[7] = he_twin[out[3]]
    out[8] = he_twin[out[4]]
    out[9] = he_twin[out[5]]


@inner_kernel
def _save(positions, he_src, he_tgt, he_cell, he_next, he_prev, cell_he, local, cells, edge_vec,
          edge_len, edge_inv, area, perimeter, q_edge, q_active, saved_he, saved_cell,
          saved_pos, saved_geo):
    """Copy the mesh entries a flip changes and the geometry :func:`_refresh_flip`
    overwrites (``saved_geo``, (N_LOCAL + 4, 6)), so that :func:`_restore` undoes both
    exactly.  (One function, not one for the mesh and one for the geometry: every
    compiled function costs about 0.15 s of a cold start.)"""
    for k in range(N_LOCAL):
        g = local[k]
        saved_he[k, 0] = he_src[g]
        saved_he[k, 1] = he_tgt[g]
        saved_he[k, 2] = he_cell[g]
        saved_he[k, 3] = he_next[g]
        saved_he[k, 4] = he_prev[g]
    for k in range(4):
        saved_cell[k] = cell_he[cells[k]]
    for k in range(2):
        v = he_src[local[k]]
        saved_pos[k, 0] = positions[v, 0]
        saved_pos[k, 1] = positions[v, 1]
    for k in range(N_LOCAL):
        g = local[k]
        saved_geo[k, 0] = edge_vec[g, 0]
        saved_geo[k, 1] = edge_vec[g, 1]
        saved_geo[k, 2] = edge_len[g]
        saved_geo[k, 3] = edge_inv[g]
    for k in range(4):
        c = cells[k]
        r = N_LOCAL + k
        saved_geo[r, 0] = area[c]
        saved_geo[r, 1] = perimeter[c]
        saved_geo[r, 2] = q_edge[c, 0]
        saved_geo[r, 3] = q_edge[c, 1]
        saved_geo[r, 4] = q_active[c, 0]
        saved_geo[r, 5] = q_active[c, 1]


@inner_kernel
def _restore(positions, he_src, he_tgt, he_cell, he_next, he_prev, cell_he, local, cells, edge_vec,
             edge_len, edge_inv, area, perimeter, q_edge, q_active, saved_he, saved_cell,
             saved_pos, saved_geo):
    for k in range(N_LOCAL):
        g = local[k]
        he_src[g] = saved_he[k, 0]
        he_tgt[g] = saved_he[k, 1]
        he_cell[g] = saved_he[k, 2]
        he_next[g] = saved_he[k, 3]
        he_prev[g] = saved_he[k, 4]
    for k in range(4):
        cell_he[cells[k]] = saved_cell[k]
    for k in range(2):
        v = he_src[local[k]]
        positions[v, 0] = saved_pos[k, 0]
        positions[v, 1] = saved_pos[k, 1]
    for k in range(N_LOCAL):
        g = local[k]
        edge_vec[g, 0] = saved_geo[k, 0]
        edge_vec[g, 1] = saved_geo[k, 1]
        edge_len[g] = saved_geo[k, 2]
        edge_inv[g] = saved_geo[k, 3]
    for k in range(4):
        c = cells[k]
        r = N_LOCAL + k
        area[c] = saved_geo[r, 0]
        perimeter[c] = saved_geo[r, 1]
        q_edge[c, 0] = saved_geo[r, 2]
        q_edge[c, 1] = saved_geo[r, 3]
        q_active[c, 0] = saved_geo[r, 4]
        q_active[c, 1] = saved_geo[r, 5]


@inner_kernel
def _refresh_flip(positions, he_src, he_tgt, he_next, he_twin, cell_he, box, local, cells,
                  edge_vec, edge_len, edge_inv, area, perimeter, q_edge):
    """Recompute the geometry a flip (or its undo) changes: the five edges at its two
    vertices (``local[0]`` and ``local[2:6]``, each with its twin) and the four cells
    (the active tensors apart: :func:`_active_tensors`).
    Returns the first of the four cells that is inverted or degenerate, or -1."""
    scalars = box_scalars(box)  # update_edge's one box type
    for k in (0, 2, 3, 4, 5):
        update_edge(positions, he_src, he_tgt, he_twin, uint64(local[k]), scalars, edge_vec,
                    edge_len, edge_inv)
    bad = -1
    for k in range(4):
        if not _edge_shape(he_next, cell_he, edge_vec, edge_len, edge_inv, area, perimeter,
                           q_edge, uint64(cells[k])) and bad < 0:
            bad = cells[k]
    return bad


# the active tensors in a loop of its own: numba keeps the reference counting of arrays used
# in a branch, which cost more than the geometry itself when it sat in every flip's call
@inner_kernel
def _active_tensors(he_next, cell_he, shape_code, edge_vec, area, q_edge, q_active, cells):
    """The active tensor of the four ``cells`` after a flip, for any ``shape_code``."""
    if shape_code == 0:
        for k in range(4):
            q_active[cells[k], 0] = q_edge[cells[k], 0]
            q_active[cells[k], 1] = q_edge[cells[k], 1]
    else:
        for k in range(4):
            c = uint64(cells[k])
            q_active[c, 0], q_active[c, 1] = _inertia_q(edge_vec, he_next, uint64(cell_he[c]),
                                                        shape_code, area[c])


@_trial_math
def _segment(x0, y0, x1, y1):
    """The path sums (shoelace term ``r0 x r1``, length, edge-tensor terms
    ``(e_x^2, e_x e_y)/l``) and the inverse length of the new segment r0 -> r1, as
    ``(sums, inv)``, taken as the geometry pass takes them (one square root, one
    division).  Those of r1 -> r0 are exactly ``(-r0 x r1, l, ...)``: IEEE subtraction
    is antisymmetric, so a reversed segment needs no second evaluation.  (The sums are a
    4-tuple, as those of :func:`_stored_segment`, so that :func:`_add` and
    :func:`_reversed` compile once.)"""
    ex = x1 - x0
    ey = y1 - y0
    length = np.sqrt(ex * ex + ey * ey)
    inv = 1.0 / length
    return (x0 * y1 - x1 * y0, length, ex * ex * inv, ex * ey * inv), inv


@_trial_math
def _stored_segment(r0, r1, ex, ey, length, inv):
    """The path sums (shoelace, length, S_xx, S_xy) of :func:`_segment` for an existing
    edge r0 -> r1 from its stored vector ``(ex, ey)``, length and inverse length: the very
    terms the cell's sums were built from."""
    return r0[0] * r1[1] - r1[0] * r0[1], length, ex * ex * inv, ex * ey * inv


@_trial_math
def _reversed(seg):
    """The path sums (shoelace, length, S_xx, S_xy) of a segment run backwards."""
    return -seg[0], seg[1], seg[2], seg[3]


@_trial_math
def _add(total, seg):
    """Path sums (shoelace, length, S_xx, S_xy) extended by one segment."""
    return total[0] + seg[0], total[1] + seg[1], total[2] + seg[2], total[3] + seg[3]


@_trial_math
def _changed_cell(cell, old, new):
    """Area, perimeter and edge tensor (Q_xx, Q_xy) of a cell given as (A, P, Q_xx, Q_xy)
    once the boundary path whose segment sums are ``old`` (shoelace, length, S_xx, S_xy)
    is replaced by the path with sums ``new`` between the same end points."""
    a = cell[0] + 0.5 * (new[0] - old[0])
    p = cell[1] + new[1] - old[1]
    sxx = (cell[2] + 0.5) * cell[1] + new[2] - old[2]
    sxy = cell[3] * cell[1] + new[3] - old[3]
    inv_p = 1.0 / p
    return a, p, sxx * inv_p - 0.5, sxy * inv_p


@_trial_math
def _cell_load(model, cell):
    """:func:`~vertexflow._kernels.forces.cell_load` of a cell given as (A, P, Q_xx, Q_xy)."""
    return cell_load(model, cell[0], cell[1], cell[2], cell[3])


@_trial_math
def _edge_pull(left, right, ex, ey, inv):
    """The force ``(fx, fy)`` of one edge (vector ``e``, inverse length ``inv``, cells
    ``left`` and ``right`` as their :func:`_cell_load`) on its source vertex: the rule of
    :func:`~vertexflow._kernels.forces.edge_force`."""
    ax, ay, tx, ty = edge_force(left[0] - right[0], left[1] - right[1], left[2] - right[2],
                                left[3] + right[3], ex, ey, inv)
    return ax + tx, ay + ty


@_trial_math
def _pull_along(left, right, ex, ey, inv, px, py):
    """The force of :func:`_edge_pull` (on the source vertex of the edge ``e``) projected
    on the unit vector ``(px, py)``."""
    fx, fy = _edge_pull(left, right, ex, ey, inv)
    return fx * px + fy * py


@_trial_math
def _cell_energy(model, a, p):
    return 0.5 * model[K_A] * (a - model[A0]) ** 2 + 0.5 * model[K_P] * (p - model[P0]) ** 2


@inner_kernel
def _vertex_force(he_cell, he_prev, he_twin, edge_vec, edge_inv, area, perimeter, q_active,
                  model, g0):
    """Force on the source vertex of half-edge ``g0``: :func:`_edge_pull` summed over the
    edges leaving it (every cell around it exists: :func:`can_flip` checked that)."""
    fx = 0.0
    fy = 0.0
    g = g0
    while True:
        left = he_cell[g]
        right = he_cell[he_twin[g]]
        pull = _edge_pull(_cell_load(model, (area[left], perimeter[left], q_active[left, 0],
                                             q_active[left, 1])),
                          _cell_load(model, (area[right], perimeter[right], q_active[right, 0],
                                             q_active[right, 1])),
                          edge_vec[g, 0], edge_vec[g, 1], edge_inv[g])
        fx += pull[0]
        fy += pull[1]
        g = he_twin[he_prev[g]]
        if g == g0:
            break
    return fx, fy


@inner_kernel
def _local_energy(area, perimeter, model, cells):
    """Energy of the four cells ``cells``: :func:`_cell_energy` summed."""
    e = 0.0
    for k in range(4):
        e += _cell_energy(model, area[cells[k]], perimeter[cells[k]])
    return e


@_scalar
def _edge_loads(edge_vec, edge_len, edge_inv, g):
    return edge_vec[g, 0], edge_vec[g, 1], edge_len[g], edge_inv[g]


@_scalar
def _cell_loads(area, perimeter, q_edge, c):
    return area[c], perimeter[c], q_edge[c, 0], q_edge[c, 1]


@_scalar
def _trial_loads(he_next, he_prev, he_twin, h, edge_vec, edge_len, edge_inv, area, perimeter,
                 q_edge, c1, c2, c3, c4):
    """Everything the trial of a flip of ``h`` reads from the mesh, straight-line loads:
    for the half-edges h, p1, n1, p2, n2 (the edge and its neighbours before and after
    it in C1 and in C2) the stored ``(e_x, e_y, length, 1/length)``, then for the cells
    C1..C4 ``(A, P, Q_xx, Q_xy)`` of the edge tensor: nine 4-tuples."""
    t = he_twin[h]
    return (_edge_loads(edge_vec, edge_len, edge_inv, h),
            _edge_loads(edge_vec, edge_len, edge_inv, he_prev[h]),
            _edge_loads(edge_vec, edge_len, edge_inv, he_next[h]),
            _edge_loads(edge_vec, edge_len, edge_inv, he_prev[t]),
            _edge_loads(edge_vec, edge_len, edge_inv, he_next[t]),
            _cell_loads(area, perimeter, q_edge, c1), _cell_loads(area, perimeter, q_edge, c2),
            _cell_loads(area, perimeter, q_edge, c3), _cell_loads(area, perimeter, q_edge, c4))


#: Rows of a column of :func:`_trial_loads` in the buffer of :func:`decide_trials`.
TRIAL_ROWS = 36

#: Columns of the buffer of trial inputs that :func:`trial_decisions` fills and decides at
#: once: 18 kB, which stays in the first-level cache.
TRIAL_CHUNK = 64


@_scalar
def _put(inp, row, k, quad):
    inp[row, k] = quad[0]
    inp[row + 1, k] = quad[1]
    inp[row + 2, k] = quad[2]
    inp[row + 3, k] = quad[3]


@_scalar
def _store_column(inp, k, loads):
    """Write the nine 4-tuples of :func:`_trial_loads` to column ``k`` of ``inp``, rows
    ``4 j .. 4 j + 3`` for the j-th (read back by :func:`_column`)."""
    _put(inp, 0, k, loads[0])
    _put(inp, 4, k, loads[1])
    _put(inp, 8, k, loads[2])
    _put(inp, 12, k, loads[3])
    _put(inp, 16, k, loads[4])
    _put(inp, 20, k, loads[5])
    _put(inp, 24, k, loads[6])
    _put(inp, 28, k, loads[7])
    _put(inp, 32, k, loads[8])


@_scalar
def _quad(inp, row, k):
    return inp[row, k], inp[row + 1, k], inp[row + 2, k], inp[row + 3, k]


@_scalar
def _column(inp, k):
    """The :func:`_trial_loads` that :func:`_store_column` wrote to column ``k``."""
    return (_quad(inp, 0, k), _quad(inp, 4, k), _quad(inp, 8, k), _quad(inp, 12, k),
            _quad(inp, 16, k), _quad(inp, 20, k), _quad(inp, 24, k), _quad(inp, 28, k),
            _quad(inp, 32, k))


@_trial_math
def _keeps_flip(rule, length, inv_length, model, loads):
    """Whether ``rule`` (lengthening or energy) keeps the flip whose mesh inputs are
    ``loads`` (:func:`_trial_loads`) to the new edge length ``length`` (``inv_length``
    its inverse), for the edge shape tensor.

    The flip changes four boundary paths (vertex a moves to ``a' = m + (length/2) p``,
    b to ``b' = m - (length/2) p``; see the figure of the module docstring):
    C1 ``x a b z -> x a' z``, C2 ``w b a y -> w b' y``, C3 ``y a x -> y b' a' x`` and
    C4 ``z b w -> z a' b' w``.  The new areas, perimeters and edge tensors of the four
    cells follow from the old ones and the segment sums of the old paths (the stored
    edges, :func:`_stored_segment`) and the new ones (four square roots; the new edge has
    the known length); the forces on a' and b' from the three edges at each.  Gives the
    same answer as making the flip and measuring, up to round-off (:func:`t1_sweep` does
    that for the inertia shape tensors).  The validity of the new cells is a select, not
    an early return, so that the loop of :func:`decide_trials` vectorizes (LLVM turns the
    two branches of the frame into selects and takes that on the rule out of the loop)."""
    (ex, ey, len_h, inv_h), q_xa, q_bz, q_wb, q_ay, cell1, cell2, cell3, cell4 = loads
    e = (ex, ey)
    e_xa, len_xa, inv_xa = (q_xa[0], q_xa[1]), q_xa[2], q_xa[3]
    e_bz, len_bz, inv_bz = (q_bz[0], q_bz[1]), q_bz[2], q_bz[3]
    e_wb, len_wb, inv_wb = (q_wb[0], q_wb[1]), q_wb[2], q_wb[3]
    e_ay, len_ay, inv_ay = (q_ay[0], q_ay[1]), q_ay[2], q_ay[3]
    px, py, x, z, w, y, ra, rb = _flip_frame(e, e_xa, e_bz, e_wb, e_ay, len_h, inv_h)
    xa = _stored_segment(x, ra, e_xa[0], e_xa[1], len_xa, inv_xa)
    ab = _stored_segment(ra, rb, e[0], e[1], len_h, inv_h)
    bz = _stored_segment(rb, z, e_bz[0], e_bz[1], len_bz, inv_bz)
    wb = _stored_segment(w, rb, e_wb[0], e_wb[1], len_wb, inv_wb)
    ay = _stored_segment(ra, y, e_ay[0], e_ay[1], len_ay, inv_ay)
    half = 0.5 * length
    a2 = (half * px, half * py)
    b2 = (-half * px, -half * py)
    xa2, inv_xa2 = _segment(x[0], x[1], a2[0], a2[1])
    a2z, inv_a2z = _segment(a2[0], a2[1], z[0], z[1])
    wb2, inv_wb2 = _segment(w[0], w[1], b2[0], b2[1])
    b2y, inv_b2y = _segment(b2[0], b2[1], y[0], y[1])
    b2a2 = _stored_segment(b2, a2, a2[0] - b2[0], a2[1] - b2[1], length, inv_length)
    # (old path, new path) of C1..C4
    n1 = _changed_cell(cell1, _add(_add(xa, ab), bz), _add(xa2, a2z))
    n2 = _changed_cell(cell2, _add(_add(wb, _reversed(ab)), ay), _add(wb2, b2y))
    n3 = _changed_cell(cell3, _add(_reversed(ay), _reversed(xa)),
                       _add(_add(_reversed(b2y), b2a2), _reversed(xa2)))
    n4 = _changed_cell(cell4, _add(_reversed(bz), _reversed(wb)),
                       _add(_add(_reversed(a2z), _reversed(b2a2)), _reversed(wb2)))
    # every new area positive and finite (a NaN fails both comparisons); a select, not a
    # branch that returns, so that a loop of trials vectorizes
    valid = ((n1[0] > 0.0) & (n1[0] < np.inf) & (n2[0] > 0.0) & (n2[0] < np.inf)
             & (n3[0] > 0.0) & (n3[0] < np.inf) & (n4[0] > 0.0) & (n4[0] < np.inf))
    if rule == ENERGY:  # the same for every trial of a loop: LLVM takes it out of the loop
        e_old = 0.0
        e_new = 0.0
        for old, cell in ((cell1, n1), (cell2, n2), (cell3, n3), (cell4, n4)):
            e_old += _cell_energy(model, old[0], old[1])
            e_new += _cell_energy(model, cell[0], cell[1])
        return valid & (e_new < e_old)
    # The new edge lengthens if (F_b' - F_a') . (b' - a') > 0, i.e. (F_b' - F_a') . p < 0
    # (b' - a' = -length p).  Of the three edges at a' (to x, z, b') and at b' (to y, w,
    # a'), the new edge pulls both ends alike but for its tension, which adds
    # 2 (T_3 + T_4) to (F_b' - F_a') . p.
    s1 = _cell_load(model, n1)
    s2 = _cell_load(model, n2)
    s3 = _cell_load(model, n3)
    s4 = _cell_load(model, n4)
    along = (_pull_along(s2, s3, y[0] - b2[0], y[1] - b2[1], inv_b2y, px, py)
             + _pull_along(s4, s2, w[0] - b2[0], w[1] - b2[1], inv_wb2, px, py)
             - _pull_along(s3, s1, x[0] - a2[0], x[1] - a2[1], inv_xa2, px, py)
             - _pull_along(s1, s4, z[0] - a2[0], z[1] - a2[1], inv_a2z, px, py)
             + 2.0 * (s3[3] + s4[3]))
    return valid & (along < 0.0)


#: Inlined twins of the trial's arithmetic (:func:`~vertexflow._kernels.inline_twins`):
#: the whole trial as one loop body, which LLVM vectorizes (calls to the compiled helpers
#: it would leave in place).  Only :func:`decide_trials` uses them, and only the kernels
#: that decide trials beforehand (the threaded time step of large tissues and
#: :func:`~vertexflow._kernels.integrate.advance_vectorized`, both compiled on first use)
#: compile it: its vectorized loop takes seconds to compile, which no cold start pays.
_INLINED = inline_twins(_TRIAL_MATH)
_keeps_flip_inlined = _INLINED["_keeps_flip"]


@inner_kernel
def decide_trials(rule, length, inv_length, params, inp, n, keep):
    """``keep[k]`` = :func:`_keeps_flip` of column ``k`` of ``inp``, for ``k < n``: the
    trials of a chunk of candidates at once, in one loop that LLVM vectorizes (four
    trials a step: 48 ns a candidate with its gather, against about 60 one by one)."""
    model = (params[K_A], params[A0], params[K_P], params[P0], params[BETA])
    for k in range(n):
        keep[k] = _keeps_flip_inlined(rule, length, inv_length, model, _column(inp, k))


@inner_kernel
def _settle(rule, new_length, inv_length, params, inp, n, keep, column_of, decisions):
    """Decide the ``n`` gathered trials and write each to the entry of ``decisions`` its
    column stands for (``column_of``)."""
    decide_trials(rule, new_length, inv_length, params, inp, n, keep)
    for j in range(n):
        decisions[column_of[j]] = KEEP if keep[j] else REJECT


@inner_kernel
def short_entries(edges, edge_len, threshold, decisions, short):
    """Write to ``short[:n]`` the entries k of ``edges`` whose edge is shorter than
    ``threshold``, in increasing order, and mark every entry of ``decisions``
    ``NOT_CANDIDATE``; return n.  One branch-free pass: the trials and the sweep then visit
    the few hundred short edges of a rhombile 1000-cell tissue instead of testing all 3000
    (a branch that mispredicts at every short edge).  Raises ``ValueError`` unless
    ``decisions`` and ``short`` have an entry per entry of ``edges`` (the pass stores to
    ``short[n]`` for every edge, short or not)."""
    if decisions.shape[0] != edges.shape[0] or short.shape[0] < edges.shape[0]:
        raise ValueError("decisions and short need one entry per entry of edges")
    n = 0
    for k in range(edges.shape[0]):
        decisions[k] = NOT_CANDIDATE
        short[n] = k
        n += edge_len[edges[k]] < threshold
    return n


@inner_kernel
def _decide_block(he_cell, he_next, he_prev, he_twin, edges, eligible, rule, new_length,
                  params, edge_vec, edge_len, edge_inv, area, perimeter, q_edge, decisions,
                  short, first, last):
    """:func:`trial_decisions` for the short entries ``short[first:last]`` of ``edges``
    (:func:`short_entries`): the candidates among them are gathered :data:`TRIAL_CHUNK` at
    a time and decided together."""
    require_columns(edge_vec, 2)
    require_columns(q_edge, 2)
    inp = np.empty((TRIAL_ROWS, TRIAL_CHUNK))
    keep = np.empty(TRIAL_CHUNK, dtype=np.bool_)
    column_of = np.empty(TRIAL_CHUNK, dtype=np.int64)
    inv_length = 1.0 / new_length
    n = np.int64(0)  # not a literal 0, for which numba would compile _settle once more
    # in a mesh larger than the caches, ask for the far inputs of the candidate some short
    # edges ahead (those of its twin, in another cell's stretch of the arrays): no effect on
    # results
    prefetching = edges.shape[0] >= PREFETCH_MIN_EDGES
    for j in range(first, last):
        if prefetching and j + TRIAL_PREFETCH_DISTANCE < last:
            t = he_twin[edges[short[j + TRIAL_PREFETCH_DISTANCE]]]
            prefetch(he_prev, t)
            prefetch(he_next, t)
            prefetch(he_cell, t)
            prefetch(edge_vec, t)
            prefetch(edge_len, t)
            prefetch(edge_inv, t)
        k = short[j]
        h = edges[k]
        # the memo as t1_sweep keeps it, written out: in an inlined helper, the call in a
        # branch keeps numba's reference counting (the sweep ran a quarter slower)
        if eligible[h] == UNKNOWN:
            ok = can_flip(he_cell, he_next, he_prev, he_twin, h)
            eligible[h] = ELIGIBLE if ok else INELIGIBLE
        if eligible[h] == INELIGIBLE:
            continue
        c1, c2, c3, c4 = t1_cells(he_cell, he_next, he_prev, he_twin, h)
        _store_column(inp, n, _trial_loads(he_next, he_prev, he_twin, h, edge_vec, edge_len,
                                           edge_inv, area, perimeter, q_edge, c1, c2, c3, c4))
        column_of[n] = k
        n += 1
        if n == TRIAL_CHUNK:
            _settle(rule, new_length, inv_length, params, inp, n, keep, column_of, decisions)
            n = np.int64(0)
    _settle(rule, new_length, inv_length, params, inp, n, keep, column_of, decisions)


@kernel
def trial_decisions(he_cell, he_next, he_prev, he_twin, edges, eligible, rule, threshold,
                    new_length, params, edge_vec, edge_len, edge_inv, area, perimeter, q_edge,
                    decisions, short):
    """Fill ``decisions`` (int8, one per entry of ``edges``) with the trial of every
    eligible edge shorter than ``threshold`` on the current state (``KEEP`` or
    ``REJECT``; ``NOT_CANDIDATE`` for the others) for ``rule`` (lengthening or energy)
    and the edge shape tensor, and ``short`` (int64, as long as ``edges``) with the short
    entries (:func:`short_entries`); fills the eligibility memo as :func:`t1_sweep` does;
    returns the number n of short entries.  :func:`t1_sweep`, given ``short[:n]``, then
    uses the decisions wherever no flip has changed the candidate's cells.  The one-thread
    form of :func:`~vertexflow._kernels.parallel.trial_decisions_parallel`;
    :func:`~vertexflow._kernels.integrate.advance_vectorized` calls it before every sweep."""
    n = short_entries(edges, edge_len, threshold, decisions, short)
    _decide_block(he_cell, he_next, he_prev, he_twin, edges, eligible, rule, new_length,
                  params, edge_vec, edge_len, edge_inv, area, perimeter, q_edge, decisions,
                  short, np.int64(0), n)
    return n


def _t1_sweep_kernel(general: bool):
    """The kernel :data:`t1_sweep`, or without ``general`` :data:`t1_sweep_in_place`, the
    sweep of the cold start's time step, which compiles only what that step needs: it
    serves the edge shape tensor only, so it decides every trial in place
    (:func:`trials_in_place`) and compiles neither the code that makes, measures and
    undoes a trial flip (the lengthening and energy rules with an inertia tensor) nor the
    inertia tensors (about 1.4 s of every cold start, whose default run uses the edge
    tensor); and it ignores ``decisions`` and ``short`` (that step has none) and decides
    every trial itself, the same flips, compiling none of the code that keeps decisions
    valid across flips (:func:`_forget_decisions`).  ``general`` is a constant of the
    compiled kernel; the kernels that decide trials beforehand take :data:`t1_sweep`,
    whose compilation (of some seconds, inertia tensors included) they share, on another
    thread or at the first threaded step."""

    @kernel
    def t1_sweep(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin, cell_he, edges,
                 eligible, box, rule, threshold, new_length, params, shape_code,
                 edge_vec, edge_len, edge_inv, area, perimeter, q_edge, q_active,
                 log_edge, log_cells, log_xy, log_step, n_logged, step, decisions, short):
        """Apply the T1 ``rule`` (a code of :data:`T1_RULES`) to every eligible edge shorter
        than ``threshold``; append each flip made to the log, with the time step ``step``.

        ``edges`` lists one half-edge per edge (``Tissue.edges``).  ``eligible`` (int8, one
        per half-edge) memoises :func:`can_flip` across sweeps (``UNKNOWN``, ``ELIGIBLE``,
        ``INELIGIBLE``): it depends on the topology only, so a collapsed edge tested at every
        step walks its cells once; every flip made forgets the edges of its four cells
        (:func:`_forget_eligibility`).  Pass zeros for a mesh the memo has not seen.

        ``edge_vec``, ``edge_len`` and the other geometry arrays hold the geometry at the
        start of the sweep; the geometry around every flip (and every tried and undone flip)
        is brought up to date at once, so that the arrays describe the mesh at the end of the
        sweep and later candidates see the moved vertices.  ``params`` and ``shape_code`` are
        the model's (forces and energy of the rules that test a flip).  The log arrays are
        filled from index ``n_logged`` while there is room.  Returns ``(n_logged, bad)``:
        the new number of logged flips and a cell left inverted by a flip of an
        unconditional rule (or -1).

        ``decisions`` (int8, one per entry of ``edges``, or empty for none) holds the
        in-place trial of every candidate evaluated before the sweep on its starting state
        (``KEEP``, ``REJECT``, ``UNDECIDED`` or ``NOT_CANDIDATE``; :func:`trial_decisions`,
        which decides them a chunk at a time in a vectorized loop, three to four times faster
        than the sweep's one-by-one trials; the threaded time step of large tissues does so
        before every sweep).
        Every flip made marks ``UNDECIDED`` the decisions it may have made stale, those of
        the short edges with an end at a vertex of its four cells (:func:`_forget_decisions`;
        the decision of a long edge is never used), so a decision left is the one the sweep
        would compute: every input of the trial (the five edge vectors at h, the four cells,
        the links of h) is as it was decided on, and the sweep makes the same flips bit for
        bit with or without decisions.  With decisions the sweep visits only the entries of
        ``short`` (int64: the entries of ``edges`` whose edge was short when they were
        decided, in increasing order, :func:`trial_decisions`) and passes over those decided
        not to flip at once, also after a flip; besides, it visits an edge a flip has made
        short that ``short`` does not hold (:func:`_forget_decisions`), and if there are two
        such at once, every later entry.  So ``edges`` must be ascending, each edge as its
        half-edge ``h < twin[h]`` (as ``Tissue.edges``; the sweep finds entries by a binary
        search), and ``short`` must list every entry whose edge is shorter than
        ``threshold``.  The serial sweep of a large tissue with a few
        flips is then a pass over its short edges (it was a pass over all edges after the
        first flip: 3.5 ms of a 10^5-cell step when the flip came first).
        """
        if not general:  # a constant
            if shape_code != 0:
                raise ValueError("t1_sweep_in_place serves the edge shape tensor only; use "
                                 "t1_sweep")
        require_columns(edge_vec, 2)
        require_columns(q_edge, 2)
        require_columns(q_active, 2)
        require_columns(log_cells, 4)
        require_columns(log_xy, 2)
        capacity = log_edge.shape[0]
        local = np.empty(N_LOCAL, dtype=np.int64)
        cells = np.empty(4, dtype=np.int64)
        if general:  # what a trial flip overwrites, to undo it (_save, _restore)
            saved_he = np.empty((N_LOCAL, 5), dtype=np.int64)
            saved_cell = np.empty(4, dtype=np.int64)
            saved_pos = np.empty((2, 2))
            saved_geo = np.empty((N_LOCAL + 4, 6))
        model = (params[K_A], params[A0], params[K_P], params[P0], params[BETA])
        thr2 = threshold * threshold
        inv_length = 1.0 / new_length
        bad = -1
        precomputed = decisions.shape[0] > 0
        if not general:  # a constant
            precomputed = False  # the sweep decides every trial itself: the same flips
        in_place = trials_in_place(rule, shape_code)
        # with decisions, visit the entries of short and the one a flip made short
        # (pending), in order; else (or after a flip that made more short) every entry
        listed = precomputed
        pending = -1
        j = 0  # the next entry of short
        k = -1
        while True:
            if n_logged >= capacity:
                break
            if listed:
                if pending >= 0 and (j == short.shape[0] or pending < short[j]):
                    k = pending
                    pending = -1
                elif j == short.shape[0]:
                    break
                else:
                    k = short[j]
                    j += 1
                if decisions[k] == REJECT or decisions[k] == NOT_CANDIDATE:
                    continue
            else:
                k += 1
                if k == edges.shape[0]:
                    break
            h = edges[k]
            if edge_len[h] >= threshold:
                continue
            # edge_vec is current (refreshed around every flip) and equals the minimum image
            # of r[tgt] - r[src] bit for bit, also for a twin (IEEE negation is exact)
            dx = edge_vec[h, 0]
            dy = edge_vec[h, 1]
            length2 = dx * dx + dy * dy
            if length2 >= thr2:
                continue
            if eligible[h] == UNKNOWN:
                ok = can_flip(he_cell, he_next, he_prev, he_twin, h)
                eligible[h] = ELIGIBLE if ok else INELIGIBLE
            if eligible[h] == INELIGIBLE:
                continue
            c1, c2, c3, c4 = t1_cells(he_cell, he_next, he_prev, he_twin, h)
            cells[0] = c1
            cells[1] = c2
            cells[2] = c3
            cells[3] = c4
            tested = rule == LENGTHENING or rule == ENERGY
            length = new_length
            if rule == DOUBLE:
                length = 2.0 * np.sqrt(length2)
            if tested and in_place:  # the edge tensor: decide without touching the mesh
                if precomputed and decisions[k] >= 0:  # still valid (_forget_decisions)
                    keep = decisions[k] == KEEP
                else:
                    keep = _keeps_flip(rule, length, inv_length, model,
                                       _trial_loads(he_next, he_prev, he_twin, h, edge_vec,
                                                    edge_len, edge_inv, area, perimeter, q_edge,
                                                    c1, c2, c3, c4))
                if not keep:
                    continue
                tested = False  # decided: make the flip
            _local_half_edges(he_next, he_prev, he_twin, h, local)
            e_before = 0.0
            if general:  # a constant: t1_sweep_in_place compiles none of this
                if tested:
                    _save(positions, he_src, he_tgt, he_cell, he_next, he_prev, cell_he, local,
                          cells, edge_vec, edge_len, edge_inv, area, perimeter, q_edge,
                          q_active, saved_he, saved_cell, saved_pos, saved_geo)
                    e_before = _local_energy(area, perimeter, model, cells)
            mx, my = flip_edge(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin,
                               cell_he, box, edge_vec, edge_len, edge_inv, h, length)
            flip_bad = _refresh_flip(positions, he_src, he_tgt, he_next, he_twin, cell_he, box,
                                     local, cells, edge_vec, edge_len, edge_inv, area, perimeter,
                                     q_edge)
            if general:  # a constant: t1_sweep_in_place compiles no inertia tensor
                _active_tensors(he_next, cell_he, shape_code, edge_vec, area, q_edge, q_active,
                                cells)
            else:  # the edge tensor: the first branch of _active_tensors, without a call
                for i in range(4):
                    q_active[cells[i], 0] = q_edge[cells[i], 0]
                    q_active[cells[i], 1] = q_edge[cells[i], 1]
            undone = False
            if general:
                if tested:
                    keep = flip_bad < 0
                    if keep and rule == LENGTHENING:
                        fax, fay = _vertex_force(he_cell, he_prev, he_twin, edge_vec, edge_inv,
                                                 area, perimeter, q_active, model, h)
                        fbx, fby = _vertex_force(he_cell, he_prev, he_twin, edge_vec, edge_inv,
                                                 area, perimeter, q_active, model, he_twin[h])
                        keep = (fbx - fax) * edge_vec[h, 0] + (fby - fay) * edge_vec[h, 1] > 0.0
                    elif keep:
                        keep = _local_energy(area, perimeter, model, cells) < e_before
                    if not keep:
                        _restore(positions, he_src, he_tgt, he_cell, he_next, he_prev, cell_he,
                                 local, cells, edge_vec, edge_len, edge_inv, area, perimeter,
                                 q_edge, q_active, saved_he, saved_cell, saved_pos, saved_geo)
                        undone = True
            if undone:
                continue
            if not tested and flip_bad >= 0 and bad < 0:
                bad = flip_bad
            _forget_eligibility(he_next, he_twin, cell_he, cells, eligible)
            if general:  # a constant: t1_sweep_in_place compiles none of this
                if precomputed:
                    extra = _forget_decisions(he_next, he_prev, he_twin, cell_he, cells, local,
                                              k, edges, decisions, short, edge_len, threshold)
                    if extra == -2 or (extra >= 0 and pending >= 0 and pending != extra):
                        listed = False  # more to visit besides short: every later entry
                    elif extra >= 0:
                        pending = extra
            log_edge[n_logged] = h
            log_cells[n_logged, 0] = c1
            log_cells[n_logged, 1] = c2
            log_cells[n_logged, 2] = c3
            log_cells[n_logged, 3] = c4
            log_xy[n_logged, 0] = mx
            log_xy[n_logged, 1] = my
            log_step[n_logged] = step
            n_logged += 1
        return n_logged, bad

    return t1_sweep


#: The T1 sweep of every rule and shape tensor.
t1_sweep = _t1_sweep_kernel(True)

#: :data:`t1_sweep` for the edge shape tensor (ValueError for another) and without
#: decisions: the sweep of the one-thread time step's default kernel.
t1_sweep_in_place = _t1_sweep_kernel(False)
