"""T1 flips one by one: invariants, flipping back, the moved edge, eligibility, and the
local geometry refresh after flips (supplement Sec. I.A; docs/model.md, "T1 transitions")."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow._kernels.t1 import can_flip
from vertexflow.physics import apply_t1_rule, flippable_edges, t1_flip


# ---------------------------------------------------------------------- T1 topology
def _short_flips(tissue, rng, n, max_length=0.25, new_length=0.05):
    done = 0
    for _ in range(n):
        edges = flippable_edges(tissue)
        d = tissue.box.displacement(tissue.positions[tissue.he_src[edges]],
                                    tissue.positions[tissue.he_tgt[edges]])
        edges = edges[np.hypot(d[:, 0], d[:, 1]) < max_length]
        if edges.size == 0:
            break
        t1_flip(tissue, rng.choice(edges), new_length)
        done += 1
    return done


def test_many_random_flips_keep_every_invariant():
    tissue = vf.voronoi(200, seed=3)
    rng = np.random.default_rng(0)
    sides_before = np.bincount(tissue.he_cell[tissue.he_cell >= 0]).sum()
    assert _short_flips(tissue, rng, 400) == 400
    tissue.validate()  # twins, cycles, orientation, Euler characteristic, area sum
    assert vf.cell_areas(tissue).sum() == pytest.approx(tissue.box.area, rel=1e-12)
    sides = np.bincount(tissue.he_cell[tissue.he_cell >= 0], minlength=tissue.n_cells)
    assert sides.min() >= 3 and sides.sum() == sides_before
    assert np.all(tissue.vertex_degrees() == 3)


def _polygons(tissue):
    """Every cell as its sorted, rounded vertex positions (labels ignored)."""
    out = []
    for c in range(tissue.n_cells):
        pts = tissue.positions[tissue.cell_vertices(c)]
        out.append(tuple(sorted(map(tuple, np.round(pts, 9)))))
    return out


def test_flip_then_flip_back_restores_the_mesh():
    tissue = vf.voronoi(100, seed=5)
    original = tissue.copy()
    neighbours = _neighbour_sets(tissue)
    for h in flippable_edges(tissue)[:20]:
        d = tissue.box.displacement(tissue.positions[tissue.he_src[h]], tissue.positions[tissue.he_tgt[h]])
        length = float(np.hypot(*d))
        c1, c2, c3, c4 = t1_flip(tissue, h, length)
        after = _neighbour_sets(tissue)
        assert c2 not in after[c1] and c4 in after[c3]
        t1_flip(tissue, h, length)  # rotating by another 90 degrees restores the edge
        tissue.validate()
        assert _neighbour_sets(tissue) == neighbours
    assert _polygons(tissue) == _polygons(original)


def _neighbour_sets(tissue):
    out = [set() for _ in range(tissue.n_cells)]
    for h in range(tissue.n_half_edges):
        a, b = tissue.he_cell[h], tissue.he_cell[tissue.he_twin[h]]
        if a >= 0 and b >= 0:
            out[a].add(int(b))
    return out


def test_flip_moves_the_edge_and_sets_its_length():
    tissue = vf.hexagonal(100, noise=0)
    h = int(flippable_edges(tissue)[0])
    a, b = tissue.he_src[h], tissue.he_tgt[h]
    d_before = tissue.box.displacement(tissue.positions[a], tissue.positions[b])
    mid = tissue.positions[a] + 0.5 * d_before
    t1_flip(tissue, h, 0.015)
    d_after = tissue.box.displacement(tissue.positions[a], tissue.positions[b])
    assert np.hypot(*d_after) == pytest.approx(0.015)
    assert np.dot(d_after, d_before) == pytest.approx(0.0, abs=1e-12)  # rotated by 90 degrees
    new_mid = tissue.positions[a] + 0.5 * d_after
    np.testing.assert_allclose(tissue.box.displacement(mid, new_mid), 0.0, atol=1e-12)


def test_t1_flip_is_the_sweeps_flip_bit_for_bit():
    # t1_flip gives the kernel only the five edges the flip reads; the sweep passes its
    # whole geometry: the flip must come out the same
    tissue = vf.voronoi(80, seed=7)
    for h in flippable_edges(tissue)[::7][:6]:
        by_hand, by_sweep = tissue.copy(), tissue.copy()
        t1_flip(by_hand, h, 0.05)
        flips = apply_t1_rule(by_sweep, vf.VertexModel(), "fixed", threshold=10.0,
                              new_length=0.05, edges=[h])
        assert len(flips) == 1
        np.testing.assert_array_equal(by_hand.positions, by_sweep.positions)
        np.testing.assert_array_equal(by_hand.halfedge_table(), by_sweep.halfedge_table())


def test_no_flip_leaves_a_cell_below_three_sides():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    # a free patch: a triangle next to a square sharing one edge
    positions = np.vstack([square, [[0.5, -0.8]]])
    tissue = vf.from_arrays(positions, [[0, 1, 2, 3], [0, 4, 1]])
    for h in range(tissue.n_half_edges):
        assert not can_flip(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, h)
    with pytest.raises(ValueError, match="cannot be flipped"):
        t1_flip(tissue, 0, 0.01)
