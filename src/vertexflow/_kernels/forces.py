"""Force kernels: the one force rule of docs/model.md, "Forces", and the energy.

``params`` is the float64 vector ``[K_A, A0, K_P, P0, beta]``
(:attr:`vertexflow.physics.VertexModel.vector`); the constants below index it.
"""

from __future__ import annotations

from numba import uint64

from . import inner_kernel, kernel
from .memory import require_columns

#: Index of each model parameter in the float64 vector the kernels receive.
K_A, A0, K_P, P0, BETA = range(5)


@inner_kernel
def cell_load(params, a, p, q_xx, q_xy):
    """The load of one cell of area ``a``, perimeter ``p`` and active shape tensor
    ``(q_xx, q_xy)``: its stress ``Sigma = K_A (A - A0) I - beta Q`` as (xx, xy, yy) and
    its tension ``T = K_P (P - P0)`` (units of K_A A0 and K_A A0^(3/2)).  ``params`` is
    the parameter vector, as the array or as a tuple of its five floats.  The one
    definition of these coefficients: the force pass (:func:`cell_coefficients`) and the
    T1 trials, which evaluate them for the cells of a flip not yet made
    (:mod:`vertexflow._kernels.t1`), call it."""
    pressure = params[K_A] * (a - params[A0])
    return (pressure - params[BETA] * q_xx, -params[BETA] * q_xy,
            pressure + params[BETA] * q_xx, params[K_P] * (p - params[P0]))


@inner_kernel
def cell_coefficients(area, perimeter, q_active, params, area_stress, tension, c):
    """Fill row ``c`` of the outputs of :func:`model_cell_coefficients`."""
    (area_stress[c, 0], area_stress[c, 1], area_stress[c, 2],
     tension[c]) = cell_load(params, area[c], perimeter[c], q_active[c, 0], q_active[c, 1])


@kernel
def model_cell_coefficients(area, perimeter, q_active, params, area_stress, tension):
    """Fill ``area_stress`` (C, 3) = (xx, xy, yy) of ``K_A (A - A0) I - beta Q`` and
    ``tension`` (C,) = ``K_P (P - P0)`` for the parameter vector ``params``."""
    require_columns(q_active, 2)
    require_columns(area_stress, 3)
    for c in range(area.shape[0]):
        cell_coefficients(area, perimeter, q_active, params, area_stress, tension, c)


@inner_kernel
def flip_cell_coefficients(area, perimeter, q_active, params, area_stress, tension, log_cells,
                           first, last):
    """Fill the rows of :func:`model_cell_coefficients` again for the four cells of each
    flip logged in ``log_cells[first:last]``: the time steps that compute the
    coefficients with the shapes, before their T1 sweep, bring them up to date after it
    (a flip changes the shapes of its four cells only)."""
    for j in range(first, last):
        for i in range(4):
            cell_coefficients(area, perimeter, q_active, params, area_stress, tension,
                              log_cells[j, i])


@inner_kernel
def edge_force(sxx, sxy, syy, tt, ex, ey, inv):
    """The force of one edge on its ends, as ``(ax, ay, tx, ty)``: the source vertex gets
    ``(ax + tx, ay + ty)``, the target ``(ax - tx, ay - ty)`` (the rule of
    :func:`distribute_forces`).  ``(sxx, sxy, syy)`` is ``Sigma_1 - Sigma_2``, ``tt`` is
    ``T_1 + T_2`` and ``(ex, ey)``, ``inv`` the edge vector and its inverse length.
    Scalars only, so that LLVM inlines it; the T1 trials call it too, for the edges of a
    flip not yet made (:mod:`vertexflow._kernels.t1`)."""
    # -(Sigma_1 - Sigma_2) . perp(e)/2 with perp(e) = (ey, -ex)
    ax = -0.5 * (sxx * ey - sxy * ex)
    ay = -0.5 * (sxy * ey - syy * ex)
    return ax, ay, tt * ex * inv, tt * ey * inv


@kernel
def distribute_forces(he_src, he_tgt, he_cell, he_twin, edges, edge_vec, edge_inv,
                      area_stress, tension, forces):
    """Overwrite ``forces`` (V, 2) with ``F_i = -sum_J [Sigma_J . dA_J/dr_i + T_J dP_J/dr_i]``
    (zero, then :func:`add_edge_forces`)."""
    require_columns(forces, 2)
    for i in range(forces.shape[0]):
        forces[i, 0] = 0.0
        forces[i, 1] = 0.0
    add_edge_forces(he_src, he_tgt, he_cell, he_twin, edges, edge_vec, edge_inv, area_stress,
                    tension, forces)


@inner_kernel
def add_edge_forces(he_src, he_tgt, he_cell, he_twin, edges, edge_vec, edge_inv, area_stress,
                    tension, forces):
    """Add to ``forces`` (V, 2) the force of every edge on its two ends, edge by edge in the
    order of ``edges``, so that on zeroed forces each vertex sums its terms from zero in
    that order (the time step zeroes them in its Euler loop, which reads them anyway:
    one pass less over them).

    Evaluated edge by edge: for the edge i -> j (vector e, unit vector t) with cell 1 on
    its left and cell 2 on its right (a missing cell counts as Sigma = 0, T = 0),

        F_i += -(Sigma_1 - Sigma_2) . perp(e)/2 + (T_1 + T_2) t,
        F_j += -(Sigma_1 - Sigma_2) . perp(e)/2 - (T_1 + T_2) t,

    with perp(e) = (e_y, -e_x).  This is the per-vertex rule of :func:`distribute_forces`
    regrouped: each edge enters dA/dr of both its end vertices with perp(e)/2 and dP/dr
    with -+t.
    """
    require_columns(edge_vec, 2)
    require_columns(area_stress, 3)
    require_columns(forces, 2)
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
        ax, ay, tx, ty = edge_force(sxx, sxy, syy, tt, edge_vec[h, 0], edge_vec[h, 1], edge_inv[h])
        i = uint64(he_src[h])
        j = uint64(he_tgt[h])
        forces[i, 0] += ax + tx
        forces[i, 1] += ay + ty
        forces[j, 0] += ax - tx
        forces[j, 1] += ay - ty


@kernel
def energy_kernel(area, perimeter, params):
    """``E = sum_J K_A/2 (A_J - A0)^2 + K_P/2 (P_J - P0)^2`` (units of K_A A0^2)."""
    e = 0.0
    for c in range(area.shape[0]):
        e += 0.5 * params[K_A] * (area[c] - params[A0]) ** 2
        e += 0.5 * params[K_P] * (perimeter[c] - params[P0]) ** 2
    return e
