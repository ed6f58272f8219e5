"""Vertex forces of the active vertex model (main text Eq. 2; docs/model.md, "Forces").

Every force in the model is of one form.  For vertex i of cell J with previous and next
vertices r- and r+ (counterclockwise),

.. math::

    \\partial A_J/\\partial r_i = \\tfrac12 (y_+ - y_-,\\; x_- - x_+), \\qquad
    \\partial P_J/\\partial r_i = t_{(i-1 \\to i)} - t_{(i \\to i+1)},

and a cell with an *area stress* :math:`\\Sigma_J` (2x2, acting through its area) and a
*line tension* :math:`T_J` (acting through its perimeter) pushes its vertices with

.. math::

    F_i = -\\sum_J \\left[ \\Sigma_J \\cdot \\partial A_J/\\partial r_i
          + T_J\\, \\partial P_J/\\partial r_i \\right].

The vertex model (energy ``E = sum_J K_A/2 (A_J - A0)^2 + K_P/2 (P_J - P0)^2``) and the
active stress ``sigma_act = -beta Q_J`` (Cauchy's rule, docs/model.md) together give

.. math::

    \\Sigma_J = K_A (A_J - A_0) I - \\beta Q_J, \\qquad T_J = K_P (P_J - P_0),

so that ``F = -dE/dr + beta sum_J Q_J . dA_J/dr``.  :func:`vertexflow._kernels.forces.distribute_forces` is the one
kernel that applies this rule, used by the time step and by every public force function.
Forces are in units of K_A A0^(3/2).
"""

from __future__ import annotations

import numpy as np

from .._kernels.forces import distribute_forces
from ..errors import ParameterError
from ..mesh import compute_geometry


def forces_from_cell_stress(tissue, sigma) -> np.ndarray:
    """Vertex forces ``F_i = -sum_J sigma_J . dA_J/dr_i`` of per-cell bulk stresses.

    This is Cauchy's rule with each edge's traction split equally between its end
    vertices (Tlili et al.; docs/model.md, "Forces").

    Parameters
    ----------
    tissue : Tissue
    sigma : array (n_cells, 2, 2) or (2, 2)
        Symmetric cell stress in units of K_A A0 (positive in tension).
    """
    sigma = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (tissue.n_cells, 2, 2))
    if not np.allclose(sigma[:, 0, 1], sigma[:, 1, 0]):
        raise ParameterError("sigma must be symmetric: sigma[:, 0, 1] != sigma[:, 1, 0]; pass "
                             "(sigma + sigma.T) / 2 for its symmetric part")
    geom = compute_geometry(tissue)
    area_stress = np.ascontiguousarray(np.stack([sigma[:, 0, 0], sigma[:, 0, 1], sigma[:, 1, 1]], 1))
    forces = np.zeros((tissue.n_verts, 2))
    distribute_forces(tissue.he_src, tissue.he_tgt, tissue.he_cell, tissue.he_twin, tissue.edges,
                      geom.edge_vec, geom.edge_inv, area_stress, np.zeros(tissue.n_cells), forces)
    return forces
