"""The memory helpers of the hot kernels (``vertexflow._kernels.memory``): the row-length
guards, the software prefetches, and the paths that large tissues take (prefetches, the
stress coefficients in the cell pass), which must give the bits of the others."""

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

import vertexflow as vf
from vertexflow._kernels.forces import distribute_forces, model_cell_coefficients
from vertexflow._kernels.geometry import cell_shape_kernel
from vertexflow._kernels.memory import PREFETCH_MIN_EDGES, prefetch
from vertexflow._kernels.t1 import NOT_CANDIDATE, trial_decisions
from vertexflow.physics import T1_RULES


def test_kernels_refuse_arrays_of_the_wrong_row_length():
    """The guards that let LLVM index by shifts are checks: a kernel given an array of
    another row length raises instead of reading past its rows."""
    tissue = vf.hexagonal(16, seed=0)
    model = vf.VertexModel(beta=0.2)
    g = model.geometry(tissue)
    c = tissue.n_cells
    stress, tension = np.zeros((c, 3)), np.zeros(c)
    model_cell_coefficients(g.area, g.perimeter, g.q_active, model.vector, stress, tension)
    forces = np.zeros((tissue.n_verts, 2))
    arguments = (tissue.he_src, tissue.he_tgt, tissue.he_cell, tissue.he_twin, tissue.edges,
                 g.edge_vec, g.edge_inv)
    distribute_forces(*arguments, stress, tension, forces)
    np.testing.assert_allclose(forces, model.forces(tissue), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="wrong number of columns"):
        distribute_forces(*arguments, stress, tension, np.zeros((tissue.n_verts, 3)))
    with pytest.raises(ValueError, match="wrong number of columns"):
        distribute_forces(*arguments, np.zeros((c, 4)), tension, forces)
    with pytest.raises(ValueError, match="wrong number of columns"):
        model_cell_coefficients(g.area, g.perimeter, np.zeros((c, 3)), model.vector, stress,
                                tension)
    with pytest.raises(ValueError, match="wrong number of columns"):
        cell_shape_kernel(tissue.positions, tissue.he_src, tissue.he_next, tissue.cell_he,
                          tissue.box.vector, 0, False, g.edge_vec, g.edge_len, g.edge_inv,
                          g.area.copy(), g.perimeter.copy(), np.zeros((c, 3)), g.q_active.copy(),
                          g.centre.copy())


@njit
def _touch(vector, matrix, index):
    prefetch(vector, index)
    prefetch(matrix, index)
    return vector[index] + matrix[index, 1]


def test_prefetch_reads_nothing_wrong_and_changes_nothing():
    vector = np.arange(10.0)
    matrix = np.arange(20.0).reshape(10, 2)
    assert _touch(vector, matrix, np.int32(3)) == 3.0 + 7.0
    assert _touch(vector, matrix, 9) == 9.0 + 19.0
    np.testing.assert_array_equal(vector, np.arange(10.0))
    np.testing.assert_array_equal(matrix, np.arange(20.0).reshape(10, 2))

    @njit
    def cube(a):
        prefetch(a, 0)

    with pytest.raises(TypingError):
        cube(np.zeros((2, 2, 2)))


def test_trials_decided_with_prefetch_equal_those_without():
    """``trial_decisions`` prefetches in meshes of at least PREFETCH_MIN_EDGES edges: the
    decisions over all edges of such a mesh equal those of the same edges passed a few
    thousand at a time, which no prefetch touches."""
    tissue = vf.voronoi(12_000, seed=2)
    assert tissue.edges.shape[0] >= PREFETCH_MIN_EDGES
    model = vf.VertexModel(beta=0.3)
    g = model.geometry(tissue)
    rule = (T1_RULES["lengthening"], 0.15, 0.2)

    def decide(edges):
        decisions = np.empty(edges.shape[0], np.int8)
        trial_decisions(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, edges,
                        np.zeros(tissue.n_half_edges, np.int8), *rule, model.vector, g.edge_vec,
                        g.edge_len, g.edge_inv, g.area, g.perimeter, g.q_edge, decisions,
                        np.empty(edges.shape[0], np.int64))
        return decisions

    whole = decide(tissue.edges)
    parts = np.concatenate([decide(part) for part in np.array_split(tissue.edges, 10)])
    np.testing.assert_array_equal(whole, parts)
    assert (whole != NOT_CANDIDATE).sum() > 1000  # many trials, prefetched ahead


def test_the_edge_pass_with_prefetch_equals_the_pass_without():
    """The edge pass prefetches in meshes of at least EDGE_PREFETCH_MIN_EDGES edges: its
    vectors, lengths and inverse lengths there equal those of the same edges passed in
    parts too small to prefetch."""
    from vertexflow._kernels.geometry import edge_vectors_kernel
    from vertexflow._kernels.memory import EDGE_PREFETCH_MIN_EDGES

    tissue = vf.hexagonal(34_000, noise=0.2, seed=3)
    assert tissue.edges.shape[0] >= EDGE_PREFETCH_MIN_EDGES
    h = tissue.n_half_edges
    results = []
    for parts in (1, 4):
        out = (np.full((h, 2), np.nan), np.full(h, np.nan), np.full(h, np.nan))
        n_short = sum(edge_vectors_kernel(tissue.positions, tissue.he_src, tissue.he_tgt,
                                          tissue.he_twin, part, tissue.box.vector, *out, 0.5)
                      for part in np.array_split(tissue.edges, parts))
        results.append((n_short, *out))
    assert not np.isnan(results[0][1]).any() and results[0][0] > 0
    for a, b in zip(*results):
        np.testing.assert_array_equal(a, b)


def test_large_tissues_fill_the_stress_coefficients_in_the_cell_pass_with_the_same_bits():
    """In tissues of at least CELL_LOADS_MIN_CELLS cells the step a run switches to
    (``advance_vectorized``) fills the stress coefficients in its cell pass, and those of
    the four cells of every flip again after the sweep: its steps, with flips and under a
    shear rate, are those of ``advance`` (a separate pass of the coefficients) bit for bit."""
    from vertexflow._kernels import integrate
    from vertexflow._kernels.memory import CELL_LOADS_MIN_CELLS

    tissue = vf.voronoi(CELL_LOADS_MIN_CELLS, seed=4)
    model = vf.VertexModel(beta=0.45)
    runs = []
    for kernel in (integrate.advance, integrate.advance_vectorized):
        sim = vf.Simulation(tissue.copy(), model, threads=1)
        sim._kernel = lambda kernel=kernel: kernel
        sim.run(30, strain_rate=0.01)
        runs.append((sim.tissue.positions, sim.tissue.he_next, sim.t1.n_total))
    assert runs[0][2] > 20, "too few flips: the test checks little of the refresh after them"
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)
