"""Cell and tissue stress (Batchelor), supplement Sec. I.B and MODEL.md.

.. math::

    \\sigma_J = \\left[K_A (A_J - A_0) + \\frac{K_P P_J (P_J - P_0)}{2 A_J}\\right] I
              + \\frac{K_P P_J (P_J - P_0)}{A_J} Q^{edge}_J - \\beta Q_J,

where the passive anisotropic part always uses the edge tensor ``Q^edge`` (it comes from
``sum_i dP/dr_i (x) r_i = P (Q^edge + I/2)``) and the active part uses the run's shape
tensor.  It equals the Batchelor stress ``-(1/A_J) sum_i F^J_i (x) r_i`` of the forces that
cell J exerts.  Tissue stress: ``sigma = sum_J A_J sigma_J / sum_J A_J``.
Stress is positive in tension, in units of K_A A0.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .forces import A0, BETA, K_A, K_P, P0
from .geometry import compute_geometry


@njit(cache=True, error_model="numpy")
def cell_stress_kernel(area, perimeter, q_edge, q_active, params, out):
    """Fill ``out`` (C, 3) with (xx, xy, yy) of the Batchelor cell stress; return the
    area-weighted tissue stress as a tuple (xx, xy, yy)."""
    txx = 0.0
    txy = 0.0
    tyy = 0.0
    total = 0.0
    for c in range(area.shape[0]):
        a = area[c]
        p = perimeter[c]
        line = params[K_P] * p * (p - params[P0]) / a
        iso = params[K_A] * (a - params[A0]) + 0.5 * line
        dev_xx = line * q_edge[c, 0] - params[BETA] * q_active[c, 0]
        dev_xy = line * q_edge[c, 1] - params[BETA] * q_active[c, 1]
        out[c, 0] = iso + dev_xx
        out[c, 1] = dev_xy
        out[c, 2] = iso - dev_xx
        txx += a * out[c, 0]
        txy += a * out[c, 1]
        tyy += a * out[c, 2]
        total += a
    return txx / total, txy / total, tyy / total


def _as_matrix(xx, xy, yy):
    return np.array([[xx, xy], [xy, yy]])


def cell_stress(tissue, model) -> np.ndarray:
    """Batchelor stress of every cell, (n_cells, 2, 2), units K_A A0."""
    geom = compute_geometry(tissue, model.shape_tensor)
    out = np.empty((tissue.n_cells, 3))
    cell_stress_kernel(geom.area, geom.perimeter, geom.q_edge, geom.q_active, model.params, out)
    return np.stack([np.stack([out[:, 0], out[:, 1]], -1), np.stack([out[:, 1], out[:, 2]], -1)], 1)


def tissue_stress(tissue, model) -> np.ndarray:
    """Area-weighted tissue stress ``sum_J A_J sigma_J / sum_J A_J`` (2, 2), units K_A A0."""
    geom = compute_geometry(tissue, model.shape_tensor)
    out = np.empty((tissue.n_cells, 3))
    return _as_matrix(*cell_stress_kernel(geom.area, geom.perimeter, geom.q_edge,
                                          geom.q_active, model.params, out))
