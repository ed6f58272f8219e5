"""Nematic-field kernels: kernel sums of point values on a regular grid, and the winding
number and orientation of every plaquette (supplement Sec. V; docs/model.md, "Topological
defects").

A grid has ``nx * ny`` nodes ``r_ij = origin + (i dx + j s dy, j dy)`` with
``lattice = (dx, dy, s)``: rows are shifted by ``s dy`` per row, so that a grid with
``s`` the Lees-Edwards strain tiles a sheared periodic box exactly (node ``(i, j + ny)``
is the image of node ``(i, j)`` in the box above, ``(i + nx, j)`` the one to the right).
``s = 0`` is the ordinary square grid.  On a *periodic* grid node indices wrap; on a
*free* grid nodes outside ``0..nx-1, 0..ny-1`` do not exist.  Fields are stored as
``(ny, nx, m)`` arrays, row ``j`` first.
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

from . import kernel


@kernel
def grid_sums_kernel(points, values, origin, lattice, nx, ny, periodic, sigma, cutoff, tophat,
                     sums, weights):
    """Add ``sum_J w(r_n - r_J) values_J`` to ``sums[j, i, :]`` and ``sum_J w(r_n - r_J)``
    to ``weights[j, i]`` for every node ``n = (i, j)`` of the grid.

    ``w(r) = exp(-|r|^2 / (2 sigma^2))`` (or ``w = 1`` when ``tophat``) for
    ``|r| < cutoff`` and 0 beyond.  On a periodic grid every image of a point within the
    cut-off counts.  Points with a non-finite coordinate are skipped.  ``points`` (n, 2),
    ``values`` (n, m); ``sums`` (ny, nx, m) and ``weights`` (ny, nx) are added to, so that
    sums over many calls accumulate.
    """
    dx = lattice[0]
    dy = lattice[1]
    shear = lattice[2]
    cut2 = cutoff * cutoff
    inv2s2 = 0.5 / (sigma * sigma)
    n_values = values.shape[1]
    # On an unsheared grid the Gaussian factorises, exp(-rx^2/2s^2) exp(-ry^2/2s^2): the x
    # factors of a point are taken once for all its rows.
    separable = shear == 0.0 and not tophat
    x_factor = np.empty(int(2.0 * cutoff / dx) + 3)
    for p in range(points.shape[0]):
        px = points[p, 0] - origin[0]
        py = points[p, 1] - origin[1]
        if not (np.isfinite(px) and np.isfinite(py)):
            continue
        i_first = int(np.ceil((px - cutoff) / dx))
        if separable:
            for k in range(x_factor.shape[0]):
                rx = (i_first + k) * dx - px
                x_factor[k] = np.exp(-rx * rx * inv2s2)
        j_lo = int(np.ceil((py - cutoff) / dy))
        j_hi = int(np.floor((py + cutoff) / dy))
        if not periodic:  # a free grid: only its own rows and columns
            j_lo = max(j_lo, 0)
            j_hi = min(j_hi, ny - 1)
        for j in range(j_lo, j_hi + 1):
            ry = j * dy - py
            rest = cut2 - ry * ry
            if rest <= 0.0:
                continue
            half = np.sqrt(rest)
            row_x = j * shear * dy
            y_factor = np.exp(-ry * ry * inv2s2)
            i_lo = int(np.ceil((px - half - row_x) / dx))
            i_hi = int(np.floor((px + half - row_x) / dx))
            if not periodic:
                i_lo = max(i_lo, 0)
                i_hi = min(i_hi, nx - 1)
            jj = uint64(j % ny)
            ii = i_lo % nx  # the wrapped column, stepped along (no division per node)
            for i in range(i_lo, i_hi + 1):
                rx = i * dx + row_x - px
                r2 = rx * rx + ry * ry
                if r2 < cut2:
                    if tophat:
                        w = 1.0
                    elif separable:
                        w = x_factor[uint64(i - i_first)] * y_factor
                    else:
                        w = np.exp(-r2 * inv2s2)
                    weights[jj, uint64(ii)] += w
                    for m in range(n_values):
                        sums[jj, uint64(ii), m] += w * values[p, m]
                ii += 1
                if ii == nx:
                    ii = 0


@njit(cache=True, inline="always")
def _step(a, b):
    """The change of a director angle from ``a`` to ``b``, wrapped into (-pi/2, pi/2]."""
    d = b - a
    if d > 0.5 * np.pi:
        d -= np.pi
    elif d <= -0.5 * np.pi:
        d += np.pi
    return d


@kernel
def plaquette_defects_kernel(q, periodic, lattice, twice_charge, corner, psi):
    """Find the plaquettes of nonzero winding number of the director field of ``q``.

    ``q`` (ny, nx, 2) holds ``(Q_xx, Q_xy)`` at the nodes (NaN: no value; plaquettes
    touching such a node are skipped).  The director angle is
    ``theta = atan2(Q_xy, Q_xx) / 2``; around the plaquette with lower-left node
    ``(i, j)`` (corners ``(i, j), (i+1, j), (i+1, j+1), (i, j+1)``, counterclockwise)
    the steps of theta, each wrapped into (-pi/2, pi/2], add up to ``2 pi k``, k its
    topological charge (a multiple of 1/2).  For every plaquette with ``k != 0`` this
    stores ``2 k`` in ``twice_charge``, ``j * nx + i`` in ``corner`` and, for
    ``k = +-1/2``, the orientation (Vromans & Giomi 2016; supplement Sec. V)

        psi = k / (1 - k) atan2(<sgn(k) d_x Q_xy - d_y Q_xx>, <d_x Q_xx + sgn(k) d_y Q_xy>)

    (NaN for other charges), the derivatives averaged along the plaquette's loop: d_x
    from its two edges along x, d_y from its two other edges (on a sheared grid
    ``d_y = d_j / dy - s d_x``).  ``psi`` is in (-pi, pi] for +1/2 and in [-pi/3, pi/3)
    for -1/2.  Returns the number of defects stored.
    """
    ny = q.shape[0]
    nx = q.shape[1]
    dx = lattice[0]
    dy = lattice[1]
    shear = lattice[2]
    theta = np.empty((ny, nx))
    for j in range(ny):
        for i in range(nx):
            theta[j, i] = 0.5 * np.arctan2(q[j, i, 1], q[j, i, 0])
    n = 0
    j_end = ny if periodic else ny - 1
    i_end = nx if periodic else nx - 1
    for j in range(j_end):
        j1 = (j + 1) % ny
        for i in range(i_end):
            i1 = (i + 1) % nx
            ta = theta[j, i]
            tb = theta[j, i1]
            tc = theta[j1, i1]
            td = theta[j1, i]
            if not (np.isfinite(ta) and np.isfinite(tb) and np.isfinite(tc) and np.isfinite(td)):
                continue
            winding = _step(ta, tb) + _step(tb, tc) + _step(tc, td) + _step(td, ta)
            k2 = int(np.rint(winding / np.pi))
            if k2 == 0:
                continue
            twice_charge[n] = k2
            corner[n] = j * nx + i
            if k2 == 1 or k2 == -1:
                sign = 1.0 if k2 > 0 else -1.0
                k = 0.5 * sign
                # loop averages of the derivatives of Q_xx (c = 0) and Q_xy (c = 1)
                dxx = 0.5 * (q[j, i1, 0] - q[j, i, 0] + q[j1, i1, 0] - q[j1, i, 0]) / dx
                dxy = 0.5 * (q[j, i1, 1] - q[j, i, 1] + q[j1, i1, 1] - q[j1, i, 1]) / dx
                dyx = 0.5 * (q[j1, i, 0] - q[j, i, 0] + q[j1, i1, 0] - q[j, i1, 0]) / dy - shear * dxx
                dyy = 0.5 * (q[j1, i, 1] - q[j, i, 1] + q[j1, i1, 1] - q[j, i1, 1]) / dy - shear * dxy
                psi[n] = k / (1.0 - k) * np.arctan2(sign * dxy - dyx, dxx + sign * dyy)
            else:
                psi[n] = np.nan
            n += 1
    return n
