"""T1 transitions (neighbour exchanges), supplement Sec. I.A and MODEL.md "Dynamics and T1".

An edge shorter than the threshold Delta_T1 is flipped: it is rotated by 90 degrees about
its midpoint and given the length ``new_length``; the two cells that shared it (C1, C2)
stop being neighbours and the two cells at its ends (C3, C4) become neighbours::

          x       z                     x   z
           \\ C1 /                        \\ /
     C3     a--b     C4        ->    C3   a    C4
           / C2 \\                         |
          y       w                       b
                                         / \\
                                        y   w

Half-edge ``h`` (a -> b, in C1) moves to C4 and its twin ``t`` (b -> a, in C2) to C3;
vertex ``a`` keeps its edge to x and takes z, vertex ``b`` keeps w and takes y.

A flip is made only when both end vertices are 3-fold, all four cells exist (no free
boundary at the edge) and are distinct, and C1 and C2 keep at least 3 sides.  Edges at
many-fold vertices are never flipped, so many-fold vertices of an input mesh (e.g. the
6-fold vertices of the rhombile tiling, supplement Sec. III.C) persist.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .box import min_image, wrap

#: Columns of the flip log kept by the kernels: half-edge, four cells, midpoint x, y.
LOG_CELLS = 4


@njit(cache=True, error_model="numpy")
def _rotate(he_twin, he_prev, h):
    """The next half-edge leaving the source of ``h``, turning clockwise."""
    return he_twin[he_prev[h]]


@njit(cache=True, error_model="numpy")
def _is_three_fold(he_twin, he_prev, h):
    g1 = _rotate(he_twin, he_prev, h)
    if g1 == h:
        return False
    g2 = _rotate(he_twin, he_prev, g1)
    if g2 == h:
        return False
    return _rotate(he_twin, he_prev, g2) == h


@njit(cache=True, error_model="numpy")
def _n_sides(he_next, h):
    n = 1
    g = he_next[h]
    while g != h:
        n += 1
        g = he_next[g]
    return n


@njit(cache=True, error_model="numpy")
def _smallest_in_cycle(he_next, h):
    """The smallest half-edge index of the ``next``-cycle through ``h``."""
    best = h
    g = he_next[h]
    while g != h:
        if g < best:
            best = g
        g = he_next[g]
    return best


@njit(cache=True, error_model="numpy")
def t1_cells(he_cell, he_next, he_prev, he_twin, h):
    """The cells (C1, C2, C3, C4) of a flip of ``h``: C1, C2 lose the edge, C3, C4 gain it."""
    t = he_twin[h]
    return (he_cell[h], he_cell[t], he_cell[he_twin[he_prev[h]]], he_cell[he_twin[he_next[h]]])


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def flip_edge(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin, cell_he,
              box, h, new_length):
    """Flip the edge of half-edge ``h`` (no eligibility check: see :func:`can_flip`).

    The edge is rotated by +90 degrees about its midpoint (vertex a moves towards C1)
    and given length ``new_length``; both vertices are wrapped into the box.
    Returns the midpoint ``(x, y)``.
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
    # geometry: rotate the edge about its midpoint
    dx, dy = min_image(positions[b, 0] - positions[a, 0], positions[b, 1] - positions[a, 1], box)
    mx = positions[a, 0] + 0.5 * dx
    my = positions[a, 1] + 0.5 * dy
    length = np.sqrt(dx * dx + dy * dy)
    if length > 0.0:
        px = -dy / length
        py = dx / length
    else:
        px = 0.0
        py = 1.0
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


@njit(cache=True, error_model="numpy")
def t1_sweep(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin, cell_he, edges, box,
             edge_len, threshold, new_length, log_edge, log_cells, log_xy, n_logged):
    """Flip every eligible edge shorter than ``threshold``; append each flip to the log.

    ``edges`` lists one half-edge per edge (``Tissue.edges``).
    ``edge_len`` holds the lengths at the start of the sweep; a candidate's length is
    recomputed before it is flipped, since earlier flips of the sweep may have moved its
    vertices.  The log arrays are filled from index ``n_logged`` while there is room.
    Returns the new number of logged flips.
    """
    capacity = log_edge.shape[0]
    for k in range(edges.shape[0]):
        if n_logged >= capacity:
            break
        h = edges[k]
        if edge_len[h] >= threshold:
            continue
        a = he_src[h]
        b = he_tgt[h]
        dx, dy = min_image(positions[b, 0] - positions[a, 0], positions[b, 1] - positions[a, 1], box)
        if dx * dx + dy * dy >= threshold * threshold:
            continue
        if not can_flip(he_cell, he_next, he_prev, he_twin, h):
            continue
        c1, c2, c3, c4 = t1_cells(he_cell, he_next, he_prev, he_twin, h)
        mx, my = flip_edge(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin,
                           cell_he, box, h, new_length)
        log_edge[n_logged] = h
        log_cells[n_logged, 0] = c1
        log_cells[n_logged, 1] = c2
        log_cells[n_logged, 2] = c3
        log_cells[n_logged, 3] = c4
        log_xy[n_logged, 0] = mx
        log_xy[n_logged, 1] = my
        n_logged += 1
    return n_logged


def _arrays(tissue):
    return (tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_cell, tissue.he_next,
            tissue.he_prev, tissue.he_twin, tissue.cell_he)


def t1_flip(tissue, half_edge: int, new_length: float) -> tuple[int, int, int, int]:
    """Flip the edge of ``half_edge`` in place; return the cells (C1, C2, C3, C4).

    Raises ``ValueError`` if the edge is not eligible (see the module docstring).
    """
    h = int(half_edge)
    if not 0 <= h < tissue.n_half_edges:
        raise ValueError(f"half_edge = {h}; valid half-edges are 0..{tissue.n_half_edges - 1}")
    if not new_length > 0:
        raise ValueError(f"new_length = {new_length!r}; expected a positive length")
    if not can_flip(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, h):
        raise ValueError(
            f"half-edge {h} cannot be flipped: its vertices must be 3-fold, its four cells "
            "distinct and inside the tissue, and both cells that lose it must keep 3 sides"
        )
    cells = t1_cells(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, h)
    flip_edge(*_arrays(tissue), tissue.box.params, h, float(new_length))
    return tuple(int(c) for c in cells)


def flippable_edges(tissue) -> np.ndarray:
    """Half-edges ``h < twin[h]`` whose edge may be flipped."""
    out = [h for h in range(tissue.n_half_edges)
           if h < tissue.he_twin[h]
           and can_flip(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, h)]
    return np.asarray(out, dtype=np.int64)
