"""Analysis kernels: hexatic order, vertex clusters and their coordination, g6(r)
(docs/model.md, "Observables")."""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

from . import inner_kernel, kernel
from .box import min_image
from .memory import require_columns

@inner_kernel
def _mid_offset(points, offsets, centre, k, c):
    """Offset ``mid - r_c`` of the midpoint of the side leaving polygon point ``k`` of
    cell ``c`` from the cell's vertex mean, and the side's squared length."""
    k2 = k + 1 if k + 1 < offsets[c + 1] else offsets[c]
    mx = 0.5 * (points[k, 0] + points[k2, 0]) - centre[c, 0]
    my = 0.5 * (points[k, 1] + points[k2, 1]) - centre[c, 1]
    return mx, my, (points[k2, 0] - points[k, 0]) ** 2 + (points[k2, 1] - points[k, 1]) ** 2


@kernel
def hexatic_kernel(points, offsets, order, centre, he_cell, he_twin, min_bond_length, psi, n_bonds):
    """Fill ``psi`` (C,) complex128 with Psi_j and ``n_bonds`` (C,) int64 with N_j.

    ``points, offsets, order`` are the unwrapped cell polygons of
    :func:`~vertexflow.mesh.cell_polygons` and ``centre`` the vertex means.  Every
    half-edge h of cell j whose twin belongs to a cell k (boundary half-edges with
    ``he_cell == -1`` are skipped) is one bond j -> k, with the exact centre difference

        r_k - r_j = (mid(h) - r_j) - (mid(twin h) - r_k),

    mid(h) - r_j the offset of the edge midpoint from the cell's vertex mean within the
    unwrapped polygon (no minimum image of the centre difference itself is taken).
    Edges shorter than ``min_bond_length`` are not bonds (0 keeps every edge).
    ``Psi_j = (1/N_j) sum exp(6 i theta_jk)``; a cell without any bond gets ``Psi_j = 0``.
    """
    require_columns(points, 2)
    require_columns(centre, 2)
    n_cells = offsets.shape[0] - 1
    n_half = he_twin.shape[0]
    point_of = np.empty(n_half, dtype=np.int64)  # the polygon point a cell's half-edge leaves
    for k in range(offsets[n_cells]):
        point_of[uint64(order[k])] = k
    # np.empty and a fill, not np.zeros: one library routine fewer to compile
    re = np.empty(n_cells)
    im = np.empty(n_cells)
    re[:] = 0.0
    im[:] = 0.0
    n_bonds[:] = 0
    for hi in range(n_half):
        h = uint64(hi)  # unsigned indices: no negative-index wraparound (16 % faster)
        t = uint64(he_twin[h])
        cj = he_cell[h]
        ck = he_cell[t]
        if h > t or cj < 0 or ck < 0:
            continue
        uj = uint64(cj)
        uk = uint64(ck)
        mhx, mhy, length2 = _mid_offset(points, offsets, centre, uint64(point_of[h]), uj)
        if length2 < min_bond_length * min_bond_length:
            continue
        mtx, mty, _ = _mid_offset(points, offsets, centre, uint64(point_of[t]), uk)
        # the bond j -> k and its reverse k -> j have the same exp(6 i theta)
        dx = mhx - mtx
        dy = mhy - mty
        # exp(6 i theta) = (z / |z|)^6 with z = dx + i dy: no trigonometry (and in real
        # arithmetic, which numba compiles faster than complex)
        inv = 1.0 / np.sqrt(dx * dx + dy * dy)
        ux = dx * inv
        uy = dy * inv
        u2x = ux * ux - uy * uy
        u2y = 2.0 * ux * uy
        u3x = u2x * ux - u2y * uy
        u3y = u2x * uy + u2y * ux
        u6x = u3x * u3x - u3y * u3y
        u6y = 2.0 * u3x * u3y
        re[uj] += u6x
        im[uj] += u6y
        re[uk] += u6x
        im[uk] += u6y
        n_bonds[uj] += 1
        n_bonds[uk] += 1
    for c in range(n_cells):
        if n_bonds[c] > 0:
            psi[c] = complex(re[c] / n_bonds[c], im[c] / n_bonds[c])
        else:
            psi[c] = 0.0 + 0.0j


@njit(cache=True)
def _find(parent, i):
    """Root of ``i`` in the union-find forest ``parent`` (with path halving)."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@kernel
def vertex_cluster_kernel(points, offsets, order, he_src, threshold, labels):
    """Cluster vertices closer than ``threshold``; fill ``labels`` (V,); return the count.

    Candidate pairs are all pairs of vertices of a common cell, at their distance within
    the unwrapped cell polygon (``points, offsets, order`` of
    :func:`~vertexflow.mesh.cell_polygons`; the minimum image for any cell smaller
    than half the box); a pair closer than ``threshold`` (strictly) is joined by
    union-find, and the clusters are the connected components.  Labels run
    0..n_clusters-1 in order of each cluster's lowest vertex index.
    """
    n_verts = labels.shape[0]
    parent = np.empty(n_verts, dtype=np.int64)  # np.arange compiles a routine of its own
    for v in range(n_verts):
        parent[v] = v
    thr2 = threshold * threshold
    for c in range(offsets.shape[0] - 1):
        for a in range(offsets[c], offsets[c + 1]):
            for b in range(a + 1, offsets[c + 1]):
                dx = points[b, 0] - points[a, 0]
                dy = points[b, 1] - points[a, 1]
                if dx * dx + dy * dy < thr2:
                    # np.int64: one specialisation of _find for int32 and int64 indices
                    ra = _find(parent, np.int64(he_src[order[a]]))
                    rb = _find(parent, np.int64(he_src[order[b]]))
                    if ra < rb:
                        parent[rb] = ra
                    elif rb < ra:
                        parent[ra] = rb
    n_clusters = 0
    for v in range(n_verts):
        r = _find(parent, v)
        if r == v:
            labels[v] = n_clusters
            n_clusters += 1
        else:
            labels[v] = labels[r]  # r < v (roots are the lowest index), already labelled
    return n_clusters


@kernel
def cluster_coordination_kernel(labels, n_clusters, he_src, he_tgt, he_twin, out):
    """Fill ``out`` (n_clusters,) with the number of edges having exactly one end in each
    cluster.  Each edge (pair of twin half-edges, boundary edges included) counts once."""
    for i in range(n_clusters):
        out[i] = 0
    for h in range(he_src.shape[0]):
        if h < he_twin[h]:
            a = labels[he_src[h]]
            b = labels[he_tgt[h]]
            if a != b:
                out[a] += 1
                out[b] += 1


@kernel
def g6_kernel(centre, psi, box, edges, uniform, sums, counts):
    """Accumulate ``Re(Psi_i conj Psi_j)`` into ``sums`` and the pair count into ``counts``
    (both (n_bins,)) over unordered pairs i < j, binned by the minimum-image centre distance
    ``|r_ij|`` into the bins ``[edges[b], edges[b+1])``.  O(C^2).  ``uniform`` says that the
    edges are equally spaced (the bin is then found by division, not by bisection)."""
    n = centre.shape[0]
    n_bins = edges.shape[0] - 1
    lo = edges[0]
    hi = edges[n_bins]
    inv_dr = n_bins / (hi - lo)
    for i in range(n):
        xi = centre[i, 0]
        yi = centre[i, 1]
        pr = psi[i].real
        pi = psi[i].imag
        for j in range(i + 1, n):
            dx, dy = min_image(centre[j, 0] - xi, centre[j, 1] - yi, box)
            r = np.sqrt(dx * dx + dy * dy)
            if r < lo or r >= hi:
                continue
            if uniform:
                b = int((r - lo) * inv_dr)
                if b >= n_bins:
                    b = n_bins - 1
                # guard against rounding at bin edges
                if r < edges[b]:
                    b -= 1
                elif r >= edges[b + 1]:
                    b += 1
            else:
                b = np.searchsorted(edges, r, side="right") - 1
            sums[b] += pr * psi[j].real + pi * psi[j].imag
            counts[b] += 1
