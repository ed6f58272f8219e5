"""Vertex forces of the active vertex model (main text Eq. 2, MODEL.md).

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
active stress ``sigma_act = -beta Q_J`` (Cauchy's rule of MODEL.md) together give

.. math::

    \\Sigma_J = K_A (A_J - A_0) I - \\beta Q_J, \\qquad T_J = K_P (P_J - P_0),

so that ``F = -dE/dr + beta sum_J Q_J . dA_J/dr``.  :func:`distribute_forces` is the one
kernel that applies this rule, used by the time step and by every public force function.
Forces are in units of K_A A0^(3/2).
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

from .geometry import compute_geometry

#: Index of each model parameter in the float64 vector the kernels receive.
K_A, A0, K_P, P0, BETA = range(5)


@njit(cache=True, error_model="numpy")
def model_cell_coefficients(area, perimeter, q_active, params, area_stress, tension):
    """Fill ``area_stress`` (C, 3) = (xx, xy, yy) of ``K_A (A - A0) I - beta Q`` and
    ``tension`` (C,) = ``K_P (P - P0)`` for the parameter vector ``params``."""
    for c in range(area.shape[0]):
        pressure = params[K_A] * (area[c] - params[A0])
        area_stress[c, 0] = pressure - params[BETA] * q_active[c, 0]
        area_stress[c, 1] = -params[BETA] * q_active[c, 1]
        area_stress[c, 2] = pressure + params[BETA] * q_active[c, 0]
        tension[c] = params[K_P] * (perimeter[c] - params[P0])


@njit(cache=True, error_model="numpy")
def distribute_forces(he_src, he_tgt, he_cell, he_twin, edges, edge_vec, edge_inv,
                      area_stress, tension, forces):
    """Overwrite ``forces`` (V, 2) with ``F_i = -sum_J [Sigma_J . dA_J/dr_i + T_J dP_J/dr_i]``.

    Evaluated edge by edge: for the edge i -> j (vector e, unit vector t) with cell 1 on
    its left and cell 2 on its right (a missing cell counts as Sigma = 0, T = 0),

        F_i += -(Sigma_1 - Sigma_2) . perp(e)/2 + (T_1 + T_2) t,
        F_j += -(Sigma_1 - Sigma_2) . perp(e)/2 - (T_1 + T_2) t,

    with perp(e) = (e_y, -e_x).  This is the per-vertex rule above regrouped: each edge
    enters dA/dr of both its end vertices with perp(e)/2 and dP/dr with -+t.
    """
    forces[:, :] = 0.0
    for k in range(edges.shape[0]):
        h = uint64(edges[k])
        c1 = he_cell[h]
        c2 = he_cell[uint64(he_twin[h])]
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        tt = 0.0
        if c1 >= 0:
            u1 = uint64(c1)
            sxx = area_stress[u1, 0]
            sxy = area_stress[u1, 1]
            syy = area_stress[u1, 2]
            tt = tension[u1]
        if c2 >= 0:
            u2 = uint64(c2)
            sxx -= area_stress[u2, 0]
            sxy -= area_stress[u2, 1]
            syy -= area_stress[u2, 2]
            tt += tension[u2]
        ex = edge_vec[h, 0]
        ey = edge_vec[h, 1]
        inv = edge_inv[h]
        # -(Sigma_1 - Sigma_2) . perp(e)/2 with perp(e) = (ey, -ex)
        ax = -0.5 * (sxx * ey - sxy * ex)
        ay = -0.5 * (sxy * ey - syy * ex)
        tx = tt * ex * inv
        ty = tt * ey * inv
        i = uint64(he_src[h])
        j = uint64(he_tgt[h])
        forces[i, 0] += ax + tx
        forces[i, 1] += ay + ty
        forces[j, 0] += ax - tx
        forces[j, 1] += ay - ty


@njit(cache=True, error_model="numpy")
def energy_kernel(area, perimeter, params):
    """``E = sum_J K_A/2 (A_J - A0)^2 + K_P/2 (P_J - P0)^2`` (units of K_A A0^2)."""
    e = 0.0
    for c in range(area.shape[0]):
        e += 0.5 * params[K_A] * (area[c] - params[A0]) ** 2
        e += 0.5 * params[K_P] * (perimeter[c] - params[P0]) ** 2
    return e


def forces_from_cell_stress(tissue, sigma) -> np.ndarray:
    """Vertex forces ``F_i = -sum_J sigma_J . dA_J/dr_i`` of per-cell bulk stresses.

    This is Cauchy's rule with each edge's traction split equally between its end
    vertices (Tlili et al.; MODEL.md, "Active stress and its vertex forces").

    Parameters
    ----------
    tissue : Tissue
    sigma : array (n_cells, 2, 2) or (2, 2)
        Symmetric cell stress in units of K_A A0 (positive in tension).
    """
    sigma = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (tissue.n_cells, 2, 2))
    if not np.allclose(sigma[:, 0, 1], sigma[:, 1, 0]):
        raise ValueError("sigma must be symmetric: sigma[:, 0, 1] != sigma[:, 1, 0]")
    geom = compute_geometry(tissue)
    area_stress = np.ascontiguousarray(np.stack([sigma[:, 0, 0], sigma[:, 0, 1], sigma[:, 1, 1]], 1))
    forces = np.zeros((tissue.n_verts, 2))
    distribute_forces(tissue.he_src, tissue.he_tgt, tissue.he_cell, tissue.he_twin, tissue.edges,
                      geom.edge_vec, geom.edge_inv, area_stress, np.zeros(tissue.n_cells), forces)
    return forces
