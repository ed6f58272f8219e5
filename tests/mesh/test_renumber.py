"""Renumbering half-edges and vertices into cell order (Tissue.renumber): the same tissue
under new numbers, each edge's half-edges a pair 2k, 2k + 1, canonical, and runs that
renumber resume bit for bit."""

import numpy as np
import pytest
import reference as ref

import vertexflow as vf
from vertexflow import defaults


@pytest.mark.parametrize("make", [lambda: vf.voronoi(40, seed=2),
                                  lambda: ref.free_square_sheet(3, noise=0.05, seed=1)])
def test_renumbering_keeps_the_tissue_and_puts_it_in_cell_order(make):
    original = make()
    tissue = ref.scrambled(original)
    before_areas = ref.areas(tissue)
    model = vf.VertexModel(beta=0.3)
    forces = model.forces(tissue)
    by_position = {tuple(p): f for p, f in zip(tissue.positions, forces)}
    assert tissue.renumber() is True
    tissue.validate()
    np.testing.assert_allclose(ref.areas(tissue), before_areas, rtol=1e-13)  # cells kept
    after = model.forces(tissue)
    for p, f in zip(tissue.positions, after):  # every vertex moved with its force
        np.testing.assert_allclose(f, by_position[tuple(p)], rtol=0, atol=1e-14)
    h = np.arange(tissue.n_half_edges)
    assert np.array_equal(tissue.he_twin, h ^ 1)  # an edge's half-edges are 2k and 2k + 1
    # edges numbered in the order of the first cell that borders them (the boundary of a
    # free sheet has cell -1), and within a cell in the order of its walk from cell_he
    cells = tissue.he_cell.astype(np.int64)
    owner = np.where(cells < 0, tissue.n_cells, cells).reshape(-1, 2).min(axis=1)
    assert np.all(np.diff(owner) >= 0)
    for c in range(tissue.n_cells):
        walk = [int(tissue.cell_he[c])]
        while int(tissue.he_next[walk[-1]]) != walk[0]:
            walk.append(int(tissue.he_next[walk[-1]]))
        assert walk[0] == min(walk)  # the walk starts at the cell's smallest half-edge
        own = [g for g in walk if owner[g // 2] == c]
        assert own == sorted(own)
    # vertices numbered in the order they first leave a half-edge
    first = np.unique(tissue.he_src, return_index=True)[1]
    assert np.all(np.diff(first) > 0)
    assert tissue.renumber() is False  # canonical: a second renumbering changes nothing


def test_edges_follow_the_new_numbers():
    tissue = ref.scrambled(vf.voronoi(30, seed=4))
    tissue.edges  # cached before
    tissue.renumber()
    expected = np.flatnonzero(tissue.he_twin > np.arange(tissue.n_half_edges))
    assert np.array_equal(tissue.edges, expected)


@pytest.fixture
def small_renumbered(monkeypatch):
    monkeypatch.setattr(defaults, "RENUMBER_MIN_CELLS", 100)
    monkeypatch.setattr(defaults, "RENUMBER_EVERY", 200)


def test_a_run_that_renumbers_resumes_bit_for_bit(small_renumbered):
    tissue = ref.scrambled(vf.voronoi(150, seed=4))
    model = vf.VertexModel(beta=0.45)
    straight = tissue.copy()
    sim = vf.Simulation(straight, model)
    sim.run(600)
    assert sim.t1.n_total > 0, "no flip: the test checks nothing of the T1 path"
    first = tissue.copy()
    sim1 = vf.Simulation(first, model)
    sim1.run(400)
    # resume from the stored form of the state at step 400, as a trajectory frame holds it
    stored = vf.Tissue.from_halfedge_table(first.positions, first.halfedge_table(), first.box)
    resumed = vf.Simulation(stored, model, step=400, t1_counter=sim1.t1)
    resumed.run(200)
    assert np.array_equal(stored.positions, straight.positions)
    assert np.array_equal(stored.halfedge_table(), straight.halfedge_table())
    assert resumed.t1.n_total == sim.t1.n_total


def test_small_tissues_are_never_renumbered():
    tissue = ref.scrambled(vf.hexagonal(100, seed=1))  # no short edge: no flip
    table = tissue.halfedge_table()
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.1))
    sim.run(100)  # from step 0, a multiple of RENUMBER_EVERY
    assert sim.t1.n_total == 0 and np.array_equal(tissue.halfedge_table(), table)
