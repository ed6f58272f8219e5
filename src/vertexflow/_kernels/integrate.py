"""The time step: overdamped explicit Euler with T1 transitions, as one numba kernel.

One step from step s to s + 1 (docs/model.md, "Dynamics", ``gamma dr_i/dt = F_i``):

1. geometry at r(s): edge vectors, areas, perimeters, shape tensors;
   a cell with non-positive or non-finite area stops the run (status ``BAD_CELL``);
2. T1 sweep, if any edge is shorter than Delta_T1: the T1 rule (``t1_rule``, a code of
   :data:`vertexflow.physics.t1.T1_RULES`) is applied to every eligible such edge, each
   flip made is logged with step s, and the geometry around it is recomputed;
3. forces ``F_i = -dE/dr_i + beta sum_J Q_J . dA_J/dr_i``;
4. ``r(s + 1) = r(s) + (dt / gamma) F``; under a shear rate, the box strain and the
   vertices then move affinely by ``rate * dt`` (supplement Sec. I.C).

:func:`advance` runs many steps without returning to Python; it returns early when
the flip log is half full so that Python can drain it.  :func:`advance_vectorized` is the
same step with the trials of the lengthening and energy rules decided a chunk at a time
before each sweep; a run switches to it once it is compiled
(:mod:`vertexflow.dynamics.background`).  Both serve the edge shape tensor, the default;
:func:`advance_inertia` is the step of the runs with an inertia shape tensor (whose
lengthening and energy rules test a flip by making and undoing it).  All release the
GIL, so that a kernel can compile on another thread while a run steps.
"""

from __future__ import annotations

import numpy as np

from . import kernel

from .forces import add_edge_forces, flip_cell_coefficients, model_cell_coefficients
from .geometry import edge_geometry_kernel, edge_geometry_loads_kernel, geometry_kernel
from .memory import CELL_LOADS_MIN_CELLS
from .t1 import (require_listed_edges, t1_sweep, t1_sweep_in_place, trial_decisions,
                 trials_in_place)


#: Status codes returned by :func:`advance`.
OK, BAD_CELL, LOG_FULL = 0, 1, 2


def _advance_kernel(vectorized_trials: bool, any_shape: bool):
    """The kernel :func:`advance`, with ``vectorized_trials`` :func:`advance_vectorized`,
    with ``any_shape`` :func:`advance_inertia`: the same steps, the trials of every T1
    sweep decided by the sweep one by one, or beforehand, a chunk of candidates at a time
    in a vectorized loop (:func:`~vertexflow._kernels.t1.trial_decisions`): the same flips
    bit for bit.  Without ``any_shape`` the kernel serves the edge shape tensor only (its
    geometry is :data:`~vertexflow._kernels.geometry.edge_geometry_kernel`, its sweep
    :data:`~vertexflow._kernels.t1.t1_sweep_in_place`, or with ``vectorized_trials``,
    which uses decisions, :data:`~vertexflow._kernels.t1.t1_sweep`) and raises ValueError
    for another.
    With ``vectorized_trials`` (and without ``any_shape``) a tissue of at least
    :data:`~vertexflow._kernels.memory.CELL_LOADS_MIN_CELLS` cells also fills the stress
    coefficients in the cell pass
    (:func:`~vertexflow._kernels.geometry.edge_geometry_loads_kernel`) and those of the four
    cells of every flip again after the sweep, one pass less over cells that do not fit
    the caches; the same bits.
    Both flags are constants of the compiled kernel, so that :func:`advance`, the kernel
    of a default run, compiles neither the vectorized loop (seconds, see
    :mod:`vertexflow.dynamics.background`) nor the trial flips and inertia tensors (about
    1.5 s) nor the sweep's use of decisions nor that cell pass."""

    @kernel
    def advance(positions, he_src, he_tgt, he_cell, he_next, he_prev, he_twin, cell_he, edges,
                box, params, shape_code, dt_over_gamma, strain_step, n_steps, t1_rule,
                t1_threshold, t1_new_length, edge_vec, edge_len, edge_inv, area, perimeter,
                q_edge, q_active, centre, log_edge, log_cells, log_xy, log_step, n_logged,
                first_step, eligible):
        """Advance ``n_steps`` steps in place; return ``(steps_done, status, cell, n_logged)``.

        ``status`` is ``OK``, ``BAD_CELL`` (``cell`` is the offending cell; the positions are
        those at the start of the failing step) or ``LOG_FULL``.  Flips are appended to the
        log arrays from index ``n_logged`` with their global step ``first_step + k``.  The
        per-cell stresses and the forces are work arrays of this call (a run holds no memory
        for them while it measures observables).  ``eligible`` (int8, one per half-edge) is
        the T1 sweep's eligibility memo (:data:`~vertexflow._kernels.t1.t1_sweep`), which
        the caller keeps from call to call while only these kernels change the mesh (zeros
        for a mesh it has not seen): a 10^5-cell run returns every 10 steps.  A nonzero
        ``strain_step`` shears the box continuously: after every step the Lees-Edwards
        strain ``box[2]`` grows by it and every vertex moves affinely,
        ``x += strain_step * y``.
        """
        if not any_shape:  # a constant
            if shape_code != 0:
                raise ValueError("advance and advance_vectorized serve the edge shape tensor "
                                 "only; use advance_inertia")
        capacity = log_edge.shape[0]
        n_verts = positions.shape[0]
        # the trials decided before each sweep (the vectorized kernel, rules that test a flip
        # in place); empty arrays: the sweep decides them itself, one by one
        decided = vectorized_trials and trials_in_place(t1_rule, shape_code)
        decisions = np.empty(edges.shape[0] if decided else 0, dtype=np.int8)
        short = np.empty(edges.shape[0] if decided else 0, dtype=np.int64)
        if vectorized_trials:  # a constant: advance compiles no check it never needs
            if decided:
                require_listed_edges(edges, he_twin)
        area_stress = np.empty((cell_he.shape[0], 3))
        tension = np.empty(cell_he.shape[0])
        forces = np.zeros((n_verts, 2))  # zeroed again by the Euler loop, which reads them
        # a tissue larger than the caches: the stress coefficients in the cell pass, and
        # those of the cells of every flip again after the sweep (the kernel a run
        # switches to; the cold start's compiles no such pass)
        loads_in_cell_pass = False
        if vectorized_trials:  # a constant
            loads_in_cell_pass = cell_he.shape[0] >= CELL_LOADS_MIN_CELLS
        for k in range(n_steps):
            n_before = n_logged
            # np.bool_: a literal False would compile a second specialisation of the kernel
            if any_shape:  # a constant picks the geometry and the sweep
                bad, n_short = geometry_kernel(positions, he_src, he_tgt, he_next, he_twin,
                                               cell_he, edges, box, shape_code, np.bool_(False),
                                               edge_vec, edge_len, edge_inv, area, perimeter,
                                               q_edge, q_active, centre, t1_threshold)
            elif loads_in_cell_pass:
                bad, n_short = edge_geometry_loads_kernel(positions, he_src, he_tgt, he_next,
                                                          he_twin, cell_he, edges, box, edge_vec,
                                                          edge_len, edge_inv, area, perimeter,
                                                          q_edge, q_active, t1_threshold,
                                                          params, area_stress, tension)
            else:
                bad, n_short = edge_geometry_kernel(positions, he_src, he_tgt, he_next, he_twin,
                                                    cell_he, edges, box, shape_code,
                                                    np.bool_(False), edge_vec, edge_len,
                                                    edge_inv, area, perimeter, q_edge, q_active,
                                                    centre, t1_threshold)
            if bad >= 0:
                return k, BAD_CELL, bad, n_logged
            if n_short > 0:
                n_listed = 0  # short entries the sweep visits (without decisions: every entry)
                if vectorized_trials:  # a constant: advance compiles no trial loop
                    if decided:
                        n_listed = trial_decisions(he_cell, he_next, he_prev, he_twin, edges,
                                                   eligible, t1_rule, t1_threshold,
                                                   t1_new_length, params, edge_vec, edge_len,
                                                   edge_inv, area, perimeter, q_edge,
                                                   decisions, short)
                # (the closure holds no kernel: numba keys its cache on a pickle of the
                # closure, which would differ from run to run)
                if any_shape or vectorized_trials:  # constants: the sweep that uses decisions
                    n_logged, bad = t1_sweep(positions, he_src, he_tgt, he_cell, he_next,
                                             he_prev, he_twin, cell_he, edges, eligible, box,
                                             t1_rule, t1_threshold, t1_new_length, params,
                                             shape_code, edge_vec, edge_len, edge_inv, area,
                                             perimeter, q_edge, q_active, log_edge, log_cells,
                                             log_xy, log_step, n_logged, first_step + k,
                                             decisions, short[:n_listed])
                else:  # the cold start's sweep, which compiles no code for decisions
                    n_logged, bad = t1_sweep_in_place(positions, he_src, he_tgt, he_cell,
                                                      he_next, he_prev, he_twin, cell_he, edges,
                                                      eligible, box, t1_rule, t1_threshold,
                                                      t1_new_length, params, shape_code,
                                                      edge_vec, edge_len, edge_inv, area,
                                                      perimeter, q_edge, q_active, log_edge,
                                                      log_cells, log_xy, log_step, n_logged,
                                                      first_step + k, decisions,
                                                      short[:n_listed])
                if bad >= 0:
                    return k, BAD_CELL, bad, n_logged
            if loads_in_cell_pass:
                flip_cell_coefficients(area, perimeter, q_active, params, area_stress, tension,
                                       log_cells, n_before, n_logged)
            else:
                model_cell_coefficients(area, perimeter, q_active, params, area_stress, tension)
            add_edge_forces(he_src, he_tgt, he_cell, he_twin, edges, edge_vec, edge_inv,
                            area_stress, tension, forces)
            for i in range(n_verts):
                positions[i, 0] += dt_over_gamma * forces[i, 0]
                positions[i, 1] += dt_over_gamma * forces[i, 1]
                forces[i, 0] = 0.0
                forces[i, 1] = 0.0
            if strain_step != 0.0:
                for i in range(n_verts):
                    positions[i, 0] += strain_step * positions[i, 1]
                box[2] += strain_step
            if 2 * n_logged >= capacity:
                return k + 1, LOG_FULL, -1, n_logged
        return n_steps, OK, -1, n_logged

    return advance


#: The one-thread time step (the edge shape tensor).
advance = _advance_kernel(False, False)

#: :func:`advance` with the T1 trials decided a chunk at a time in a vectorized loop:
#: 15 % faster in the rhombile and fluid regimes at N = 1000, but seconds to compile.
advance_vectorized = _advance_kernel(True, False)

#: :func:`advance` for the runs with an inertia shape tensor (and any T1 rule).
advance_inertia = _advance_kernel(False, True)
