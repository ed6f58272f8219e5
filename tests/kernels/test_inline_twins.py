"""The numba-inlined twins of compiled helpers (``vertexflow._kernels.inline_twins``)."""

import numpy as np
from numba import njit

import vertexflow as vf
from vertexflow._kernels import box, geometry, parallel, t1
from vertexflow.mesh import Geometry


def test_twins_see_their_own_modules_and_call_one_another():
    keeps, frame = t1._INLINED["_keeps_flip"], t1._INLINED["_flip_frame"]
    assert keeps.py_func.__globals__["_flip_frame"] is frame  # the twin, not the helper
    assert t1._keeps_flip.py_func.__globals__["_flip_frame"] is t1._flip_frame  # untouched
    assert keeps.py_func.__globals__["K_A"] == t1.K_A
    # each twin sees its own module's globals: the threaded edge update's twin (geometry)
    # calls the twin of min_image (box), whose globals are box's
    edge_globals = parallel._update_edge.py_func.__globals__
    assert edge_globals["min_image"] is parallel._INLINED["min_image"]
    assert edge_globals["min_image"].py_func.__globals__["MAX_IMAGES"] == box.MAX_IMAGES
    assert geometry.update_edge.py_func.__globals__["min_image"] is box.min_image


def test_an_inlined_twin_computes_what_its_original_does():
    """The threaded kernels' twin of the edge update, against the compiled geometry pass."""
    tissue = vf.hexagonal(16, seed=3)
    vf.perturb(tissue, 0.2, seed=5)  # edges of every direction, some across the box
    twin = parallel._update_edge

    @njit
    def edges_by_twin(positions, he_src, he_tgt, he_twin, edges, box_vector, vec, length, inv):
        for k in range(edges.shape[0]):
            twin(positions, he_src, he_tgt, he_twin, np.uint64(edges[k]), box_vector, vec,
                 length, inv)

    ours = Geometry.empty(tissue.n_half_edges, tissue.n_cells)
    edges_by_twin(tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_twin, tissue.edges,
                  tissue.box.vector, ours.edge_vec, ours.edge_len, ours.edge_inv)
    reference = vf.compute_geometry(tissue)
    np.testing.assert_array_equal(ours.edge_vec, reference.edge_vec)
    np.testing.assert_array_equal(ours.edge_len, reference.edge_len)
    np.testing.assert_array_equal(ours.edge_inv, reference.edge_inv)
