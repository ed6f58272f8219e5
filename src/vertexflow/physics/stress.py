"""Cell and tissue stress (Batchelor), supplement Sec. I.B and docs/model.md, "Stress".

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

from .._kernels.stress import cell_stress_kernel
from ..mesh import compute_geometry


def _as_matrix(xx, xy, yy):
    return np.array([[xx, xy], [xy, yy]])


def cell_stress(tissue, model) -> np.ndarray:
    """Batchelor stress of every cell, (n_cells, 2, 2), units K_A A0."""
    geom = compute_geometry(tissue, model.shape_tensor)
    out = np.empty((tissue.n_cells, 3))
    cell_stress_kernel(geom.area, geom.perimeter, geom.q_edge, geom.q_active, model.vector, out)
    return np.stack([np.stack([out[:, 0], out[:, 1]], -1), np.stack([out[:, 1], out[:, 2]], -1)], 1)


def tissue_stress(tissue, model) -> np.ndarray:
    """Area-weighted tissue stress ``sum_J A_J sigma_J / sum_J A_J`` (2, 2), units K_A A0."""
    geom = compute_geometry(tissue, model.shape_tensor)
    out = np.empty((tissue.n_cells, 3))
    return _as_matrix(*cell_stress_kernel(geom.area, geom.perimeter, geom.q_edge,
                                          geom.q_active, model.vector, out))
