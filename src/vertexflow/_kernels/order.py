"""Renumbering of half-edges and vertices into a memory order that follows the cells.

T1 flips move half-edges between cells and leave a cell's half-edges and vertices spread
over the arrays; at 10^5 cells, where the arrays no longer fit in the caches, the time
step then waits on memory.  :func:`renumber_kernel` gives them an order that follows the
cells again, in which every edge's two half-edges are neighbours (``2k`` and ``2k + 1``):

- the cells are visited in their order (cells keep their numbers, so T1 logs, T1 rates
  and anything else that names cells stay valid; the builders number cells row by row,
  which is already a spatially coherent order);
- each cell is walked from the half-edge of it that has the smallest new number so far
  (the twin of an edge numbered by an earlier cell), or from its ``cell_he`` if none, and
  every edge not numbered yet gets the next pair, the walked half-edge ``2k`` and its twin
  ``2k + 1``;
- vertices are numbered in the order in which they first leave a half-edge.

The edge pass then writes the two entries of an edge to one cache line, and a T1 trial
finds the twin's entries next to the edge's: at 10^5 cells the edge and force passes take
13-20 % and 6-15 % less time than in the block order of the cells' half-edges that
:meth:`~vertexflow.mesh.Tissue.from_polygons` builds (docs/speed.md).  The walk start
of every cell (``cell_he``) is its smallest half-edge, as T1 flips keep it.

The order is canonical: renumbering a renumbered tissue changes nothing (each cell's walk
starts at its smallest half-edge, which is where the renumbering walked it from), so a run
that renumbers at fixed steps resumes bit for bit from a frame stored at such a step.
"""

from __future__ import annotations

import numpy as np

from . import kernel


@kernel
def renumber_kernel(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin, cell_he):
    """Renumber in place (see the module docstring); return whether anything moved.
    Needs two work arrays of one entry per half-edge."""
    n_h = he_src.shape[0]
    n_v = positions.shape[0]
    new_he = np.full(n_h, -1, dtype=np.int64)
    k = 0  # half-edges numbered so far
    moved = False
    for c in range(cell_he.shape[0]):
        start = cell_he[c]
        best = n_h
        h = start
        while True:  # the half-edge of c numbered first, by an earlier cell
            if new_he[h] >= 0 and new_he[h] < best:
                best = new_he[h]
                start = h
            h = he_next[h]
            if h == cell_he[c]:
                break
        h = start
        while True:
            if new_he[h] < 0:
                new_he[h] = k
                new_he[he_twin[h]] = k + 1
                k += 2
            h = he_next[h]
            if h == start:
                break
        if start != cell_he[c]:
            moved = True
            cell_he[c] = start  # its smallest half-edge, renumbered below
    for h in range(n_h):  # an edge no cell borders (none in a valid tissue), in old order
        if new_he[h] < 0:
            new_he[h] = k
            new_he[he_twin[h]] = k + 1
            k += 2
    work = np.empty_like(he_next)  # the dtype of the tissue's index arrays
    for h in range(n_h):  # work = old half-edge of every new one
        work[new_he[h]] = h
    new_vert = np.full(n_v, -1, dtype=np.int64)
    m = 0
    for j in range(n_h):
        v = he_src[work[j]]
        if new_vert[v] < 0:
            new_vert[v] = m
            m += 1
    for h in range(n_h):
        if new_he[h] != h:
            moved = True
    for v in range(n_v):
        if new_vert[v] != v:
            moved = True
    if not moved:
        return False
    for arr, mapping in ((he_src, new_vert), (he_tgt, new_vert), (he_next, new_he),
                         (he_prev, new_he), (he_twin, new_he)):
        for h in range(n_h):
            work[new_he[h]] = mapping[arr[h]]
        arr[:] = work
    for h in range(n_h):
        work[new_he[h]] = he_cell[h]
    he_cell[:] = work
    for c in range(cell_he.shape[0]):
        cell_he[c] = new_he[cell_he[c]]
    moved_pos = np.empty_like(positions)
    for v in range(n_v):
        moved_pos[new_vert[v], 0] = positions[v, 0]
        moved_pos[new_vert[v], 1] = positions[v, 1]
    positions[:, :] = moved_pos
    return True
