"""The numba-inlined twins of compiled helpers (``vertexflow._kernels.inline_twins``)."""

import numpy as np
from numba import njit

import vertexflow as vf
from vertexflow._kernels import box, geometry, inline_twins
from vertexflow.mesh import Geometry


def test_twins_see_their_own_modules_and_call_one_another():
    twins = inline_twins({"min_image": box.min_image.py_func,
                          "update_edge": geometry.update_edge.py_func})
    edge_globals = twins["update_edge"].py_func.__globals__
    assert edge_globals["min_image"] is twins["min_image"]  # not the compiled helper
    assert edge_globals["np"] is np
    assert twins["min_image"].py_func.__globals__["MAX_IMAGES"] == box.MAX_IMAGES
    assert geometry.update_edge.py_func.__globals__["min_image"] is box.min_image  # untouched


def test_an_inlined_twin_computes_what_its_original_does():
    tissue = vf.hexagonal(16, seed=3)
    vf.perturb(tissue, 0.2, seed=5)  # edges of every direction, some across the box
    twin = inline_twins({"min_image": box.min_image.py_func,
                         "update_edge": geometry.update_edge.py_func})["update_edge"]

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
