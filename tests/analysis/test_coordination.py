"""Vertex clusters and Z: exact lattice values, rosettes, brute force."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow import analysis as ob
from vertexflow.errors import ParameterError

from patches import rhombile, six_triangles, rosette, reference_clusters
from reference import with_short_edge


# ---------------------------------------------------------------------- coordination
def test_z_honeycomb_is_three():
    hexa = vf.hexagonal(100, noise=0)
    assert ob.coordination(hexa) == 3.0
    labels, coord = ob.vertex_clusters(hexa)
    np.testing.assert_array_equal(labels, np.arange(hexa.n_verts))
    assert np.all(coord == 3)


def test_z_short_edge_gives_a_four_fold_cluster():
    hexa = vf.hexagonal(100, noise=0)
    h = int(np.flatnonzero(hexa.he_src == 17)[0])
    tissue = with_short_edge(hexa, h, 0.005)
    s, t = tissue.he_src[h], tissue.he_tgt[h]
    labels, coord = ob.vertex_clusters(tissue, threshold=0.01)
    assert labels[s] == labels[t]
    assert len(coord) == tissue.n_verts - 1
    assert coord[labels[s]] == 4
    assert np.sum(coord == 4) == 1 and np.sum(coord == 3) == tissue.n_verts - 2
    expected = (3 * (tissue.n_verts - 2) + 4) / (tissue.n_verts - 1)
    assert ob.coordination(tissue) == pytest.approx(expected, abs=1e-14)
    z_i = ob.vertex_coordination(tissue)
    assert z_i[s] == z_i[t] == 4 and np.sum(z_i > 3) == 2
    # the edge is longer than a smaller threshold: two 3-fold vertices again
    assert ob.coordination(tissue, threshold=0.004) == 3.0


def test_z_short_edge_across_periodic_boundary():
    hexa = vf.hexagonal(100, noise=0)
    vec = hexa.box.displacement(hexa.positions[hexa.he_src], hexa.positions[hexa.he_tgt])
    raw = hexa.positions[hexa.he_tgt] - hexa.positions[hexa.he_src]
    h = int(np.flatnonzero(np.any(np.abs(vec - raw) > 1.0, axis=1))[0])  # crosses the boundary
    tissue = with_short_edge(hexa, h, 0.005)
    expected = (3 * (tissue.n_verts - 2) + 4) / (tissue.n_verts - 1)
    assert ob.coordination(tissue) == pytest.approx(expected, abs=1e-14)


def test_z_genuine_six_fold_vertex():
    patch = six_triangles()
    labels, coord = ob.vertex_clusters(patch)
    assert coord[labels[0]] == 6
    assert np.all(coord[labels[1:]] == 3)  # ring vertices: two boundary edges and a spoke
    assert ob.coordination(patch) == pytest.approx(24 / 7, abs=1e-14)


def test_z_rosette_of_four_vertices_is_six():
    patch = rosette()
    labels, coord = ob.vertex_clusters(patch)
    assert len(set(labels[6:].tolist())) == 1  # o, p, q, r form one cluster
    assert coord[labels[6]] == 6  # k + 2 for k = 4
    assert len(coord) == 7
    assert ob.coordination(patch) == pytest.approx(24 / 7, abs=1e-14)
    assert ob.coordination(patch, threshold=1e-3) == 3.0  # all ten vertices 3-fold


def test_z_perfect_rhombile_is_four():
    tissue, hexa = rhombile((4, 4))
    labels, coord = ob.vertex_clusters(tissue)
    assert ob.coordination(tissue) == pytest.approx(4.0, abs=1e-14)
    assert np.sum(coord == 6) == hexa.n_cells and np.sum(coord == 3) == 2 * hexa.n_cells


def test_z_matches_brute_force_on_voronoi():
    tissue = vf.voronoi(200, seed=2, noise=0.01)
    for threshold in (0.01, 0.05, 0.2):
        labels, coord = ob.vertex_clusters(tissue, threshold)
        ref_labels, ref_coord = reference_clusters(tissue, threshold)
        # same partition, same coordination (labels may be numbered differently)
        pairs = set(zip(labels.tolist(), ref_labels.tolist()))
        assert len(pairs) == len(coord) == len(ref_coord)
        mapping = dict(pairs)
        np.testing.assert_array_equal(ref_coord[[mapping[i] for i in range(len(coord))]], coord)


def test_z_rejects_bad_threshold():
    hexa = vf.hexagonal(100, noise=0)
    for bad in (0.0, -0.01, np.nan, np.inf, "0.01", True):
        with pytest.raises(ParameterError, match="threshold"):
            ob.coordination(hexa, threshold=bad)
    with pytest.raises(ParameterError, match="Tissue"):
        ob.psi6(hexa.positions)
