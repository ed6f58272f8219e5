"""The link checks of :meth:`vertexflow.mesh.Tissue.check_arrays` in one kernel.

Every public computation on a tissue, and every run, checks its index arrays before a
kernel reads them.  As NumPy expressions those checks cost 11 ms at 10^5 cells (a run
of 100 steps on two threads takes about 250 ms there); here they are two passes over the
half-edges.
"""

from __future__ import annotations

from . import kernel

#: The checks of :func:`first_link_failures`, in the order in which
#: ``Tissue.check_arrays`` reports them (ranges of the index arrays, then links), as the
#: messages it raises: ``str.format`` fields ``index`` (the first failing half-edge),
#: ``last_vertex``, ``last_half_edge`` and ``last_cell`` (the largest valid indices).
LINK_FAILURES = (
    "he_src holds indices outside 0..{last_vertex}",
    "he_tgt holds indices outside 0..{last_vertex}",
    "he_next holds indices outside 0..{last_half_edge}",
    "he_prev holds indices outside 0..{last_half_edge}",
    "he_twin holds indices outside 0..{last_half_edge}",
    "cell_he holds indices outside 0..{last_half_edge}",
    "he_cell holds values outside -1..{last_cell}",
    "half-edge {index}: twin of twin is not the half-edge itself",
    "half-edge {index}: next does not start where the half-edge ends (src[next] != tgt)",
    "half-edge {index}: prev[next[h]] != h",
    "half-edge {index}: next leaves the cell (cell[next] != cell)",
    "the edge list does not match the twins (rebuild the tissue)",
)


@kernel
def first_link_failures(he_src, he_tgt, he_cell, he_next, he_prev, he_twin, cell_he, edges,
                        n_verts, n_cells, first):
    """Fill ``first`` (one entry per :data:`LINK_FAILURES`) with the first index that fails
    each check, or -1.

    Ranges: ``he_src``, ``he_tgt`` in ``0..n_verts - 1``, ``he_next``, ``he_prev``,
    ``he_twin`` (indexed by half-edge) and ``cell_he`` (by cell) in ``0..H - 1``,
    ``he_cell`` in ``-1..n_cells - 1``.  Only if every index is in range are the links
    checked (they index with those arrays): ``twin[twin[h]] == h``,
    ``src[next[h]] == tgt[h]``, ``prev[next[h]] == h``, ``cell[next[h]] == cell[h]``, and
    every entry ``e`` of ``edges`` a half-edge with ``twin[e] >= e`` (the entry's index).
    """
    n_half = he_src.shape[0]
    # no failure yet: above every index; the first failures are locals, held in registers
    none = n_half + cell_he.shape[0] + edges.shape[0]
    src = tgt = nxt = prv = twn = cel = none
    for h in range(n_half):  # ascending: the first failure of each check is its minimum
        if not 0 <= he_src[h] < n_verts:
            src = min(src, h)
        if not 0 <= he_tgt[h] < n_verts:
            tgt = min(tgt, h)
        if not 0 <= he_next[h] < n_half:
            nxt = min(nxt, h)
        if not 0 <= he_prev[h] < n_half:
            prv = min(prv, h)
        if not 0 <= he_twin[h] < n_half:
            twn = min(twn, h)
        if not -1 <= he_cell[h] < n_cells:
            cel = min(cel, h)
    cell = none
    for c in range(cell_he.shape[0]):
        if not 0 <= cell_he[c] < n_half:
            cell = c
            break
    twin_twin = src_next = prev_next = cell_next = edge = none
    if min(src, tgt, nxt, prv, twn, cell, cel) == none:  # every index in range
        for h in range(n_half):
            n = he_next[h]
            if he_twin[he_twin[h]] != h:
                twin_twin = min(twin_twin, h)
            if he_src[n] != he_tgt[h]:
                src_next = min(src_next, h)
            if he_prev[n] != h:
                prev_next = min(prev_next, h)
            if he_cell[n] != he_cell[h]:
                cell_next = min(cell_next, h)
        for k in range(edges.shape[0]):
            e = edges[k]
            if not 0 <= e < n_half or he_twin[e] < e:
                edge = k
                break
    found = (src, tgt, nxt, prv, twn, cell, cel, twin_twin, src_next, prev_next, cell_next, edge)
    for k in range(first.shape[0]):
        first[k] = found[k] if found[k] != none else -1
