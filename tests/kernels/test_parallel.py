"""The multi-threaded time step of large tissues (vertexflow._kernels.parallel): the
forces and trajectories of the one-thread kernel bit for bit, independent of the thread
count and of chunking, and the forces of the NumPy reference."""

import numba
import numpy as np
import pytest
import reference as ref

import vertexflow as vf
from vertexflow import defaults
from vertexflow._kernels import forces, integrate, parallel

TWO_THREADS = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                                 reason="numba has a single thread")


@pytest.fixture
def small_parallel(monkeypatch):
    """Tissues of 100 cells or more take the parallel kernels (small, so the test is fast)."""
    monkeypatch.setattr(defaults, "PARALLEL_MIN_CELLS", 100)


def _split(tissue, n_parts):
    """The threaded kernel's split of the edges of ``tissue`` into ``n_parts`` parts."""
    owner, shared, spare, split = parallel.split_memos(tissue.n_verts, tissue.edges, n_parts)
    split[2] = parallel.split_edges(tissue.he_src, tissue.he_twin, tissue.edges, n_parts, owner,
                                    shared)
    return owner, shared[:split[2]].copy(), spare


def _split_by_hand(tissue, n_parts):
    """``owner`` and ``shared`` of the split, from their definitions."""
    edges = tissue.edges
    part = np.empty(tissue.n_half_edges, np.int64)  # the part of every half-edge's edge
    for k, h in enumerate(edges):
        part[h] = part[tissue.he_twin[h]] = k * n_parts // len(edges)
    parts_at = [set() for _ in range(tissue.n_verts)]
    for h in range(tissue.n_half_edges):
        parts_at[tissue.he_src[h]].add(part[h])
    owner = np.array([min(p) if len(p) == 1 else parallel.SHARED for p in parts_at])
    ends = (tissue.he_src[edges], tissue.he_tgt[edges])
    shared = edges[(owner[ends[0]] == parallel.SHARED) | (owner[ends[1]] == parallel.SHARED)]
    return owner, shared


def _threaded_forces(tissue, model, n_parts):
    """The forces of forces_parallel on ``n_parts`` parts, read off the Euler step it makes
    from r = 0 with dt/gamma = 1 (0 + 1 * F is F bit for bit), which it checks against a
    real step; it must leave its force and spare arrays zero."""
    g = vf.compute_geometry(tissue, model.shape_tensor)
    area_stress, tension = np.empty((tissue.n_cells, 3)), np.empty(tissue.n_cells)
    forces.model_cell_coefficients(g.area, g.perimeter, g.q_active, model.vector, area_stress,
                                   tension)
    owner, shared, spare = _split(tissue, n_parts)
    if n_parts > 1:
        assert np.count_nonzero(owner == parallel.SHARED) > 3, "no vertex where parts meet"

    def moved(start, dt):
        out = start.copy()
        work = np.zeros_like(out)
        parallel.forces_parallel(tissue.he_src, tissue.he_tgt, tissue.he_cell, tissue.he_twin,
                                 tissue.edges, g.edge_vec, g.edge_inv, area_stress, tension,
                                 n_parts, owner, shared, spare, work, out, dt, 0.0)
        assert not work.any() and not spare.any()
        return out

    threaded = moved(np.zeros_like(tissue.positions), 1.0)
    dt = 0.01
    assert np.array_equal(moved(tissue.positions, dt), tissue.positions + dt * threaded)
    return threaded


@pytest.mark.parametrize("n_parts", [1, 2, 3, 7])
@pytest.mark.parametrize("shape", ["edge", "area_inertia"])
@pytest.mark.parametrize("order", ["built", "renumbered"])
def test_threaded_forces_are_the_scattered_ones_bit_for_bit_and_the_reference(order, shape,
                                                                               n_parts):
    """On any number of parts (more than threads, or as many: then two threads add to the
    vertices where parts meet at once, and what they leave must be overwritten), in the
    order a Voronoi tissue is built in (most vertices shared) and in memory order (parts
    that are regions, few shared)."""
    tissue = vf.voronoi(60 if order == "built" else 400, seed=3)
    if order == "renumbered":
        tissue.renumber()
    tissue = ref.sheared(tissue, 0.3)
    model = vf.VertexModel(beta=0.4, P0=3.7, shape_tensor=shape)
    threaded = _threaded_forces(tissue, model, n_parts)
    scale = np.abs(threaded).max()
    # the scatter's terms summed in the scatter's order
    np.testing.assert_array_equal(threaded, model.forces(tissue))
    np.testing.assert_allclose(threaded, ref.forces(tissue, model), rtol=0, atol=1e-12 * scale)


def test_threaded_forces_on_a_free_sheet():
    tissue = ref.free_square_sheet(3, noise=0.05, seed=2)
    model = vf.VertexModel(beta=0.2)
    threaded = _threaded_forces(tissue, model, 2)
    np.testing.assert_array_equal(threaded, model.forces(tissue))
    np.testing.assert_allclose(threaded, ref.forces(tissue, model), rtol=0, atol=1e-12)


def test_the_split_of_the_edges_updated_at_the_flips_equals_a_fresh_split():
    from vertexflow.physics.t1 import flippable_edges, t1_flip

    tissue = vf.voronoi(60, seed=3)
    n_parts = 3
    owner, shared, _ = _split(tissue, n_parts)
    by_hand = _split_by_hand(tissue, n_parts)
    np.testing.assert_array_equal(owner, by_hand[0])
    np.testing.assert_array_equal(shared, by_hand[1])
    flipped = []
    for h in flippable_edges(tissue)[::3]:
        if len(flipped) < 8 and h in flippable_edges(tissue):  # still, after the others
            t1_flip(tissue, h, 0.05)
            flipped.append(h)
    flipped = np.array(flipped)
    tissue.validate()
    before = owner.copy()
    memo = np.empty(tissue.n_edges, dtype=shared.dtype)
    memo[:shared.shape[0]] = shared
    n = parallel.update_split(tissue.he_src, tissue.he_prev, tissue.he_twin, tissue.edges,
                              n_parts, flipped, owner, memo, shared.shape[0])
    fresh = _split(tissue, n_parts)
    assert len(flipped) == 8 and not np.array_equal(fresh[0], before), "the flips changed nothing"
    np.testing.assert_array_equal(owner, fresh[0])
    np.testing.assert_array_equal(memo[:n], fresh[1])


def test_the_split_is_of_at_least_one_part():
    tissue = vf.voronoi(20, seed=1)
    with pytest.raises(ValueError, match="at least one part"):
        parallel.split_memos(tissue.n_verts, tissue.edges, 0)


def _fluid(seed=4):
    tissue = vf.voronoi(150, seed=seed)
    model = vf.VertexModel(beta=0.45)
    return tissue, model


def test_only_large_tissues_on_several_threads_take_the_parallel_kernels(small_parallel):
    tissue, model = _fluid()
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        assert vf.Simulation(tissue, model)._kernel() is integrate.advance
        if numba.config.NUMBA_NUM_THREADS > 1:
            numba.set_num_threads(2)
            assert vf.Simulation(tissue, model)._kernel() is parallel.advance_parallel
            assert vf.Simulation(vf.voronoi(50, seed=1), model)._kernel() is integrate.advance
    finally:
        numba.set_num_threads(threads)


@TWO_THREADS
@pytest.mark.parametrize("order", ["built", "renumbered"])
def test_trajectories_do_not_depend_on_the_thread_count_or_on_chunks(small_parallel, order):
    tissue, model = _fluid()
    if order == "renumbered":  # few vertices where the threads' parts of the edges meet
        tissue.renumber()
    runs = []
    for threads, chunks in ((1, [400]), (2, [400]), (2, [200, 200])):  # records every 100
        t = tissue.copy()
        sim = vf.Simulation(t, model, threads=threads)
        for n in chunks:
            sim.run(n)
        runs.append((t.positions, t.he_next, sim.t1.n_total))
    assert runs[0][2] > 0, "no flip: the test checks nothing of the T1 path"
    for k, other in enumerate(runs[1:], 1):
        assert np.array_equal(runs[0][0], other[0]), k
        assert np.array_equal(runs[0][1], other[1]) and runs[0][2] == other[2], k


@pytest.mark.parametrize("rule, shape", [("lengthening", "edge"), ("energy", "edge"),
                                         ("fixed", "area_inertia")])
def test_the_parallel_kernel_makes_the_serial_kernels_arithmetic(rule, shape):
    """On one thread as on all of numba's, with flips, under a shear rate: the same bits."""
    model = vf.VertexModel(beta=0.45, shape_tensor=shape)
    results = []
    serial = integrate.advance if shape == "edge" else integrate.advance_inertia
    for kernel, threads in ((serial, 1), (parallel.advance_parallel, 1),
                            (parallel.advance_parallel, numba.config.NUMBA_NUM_THREADS)):
        tissue = vf.voronoi(150, seed=5)
        sim = vf.Simulation(tissue, model, t1_rule=rule)
        sim._kernel = lambda kernel=kernel: kernel
        sim.threads = threads
        sim.run(300, strain_rate=0.01)
        results.append((tissue.positions, tissue.he_next, tissue.box.strain, sim.t1.n_total))
    assert results[0][3] > 5, "too few flips: the test checks little of the T1 path"
    for other in results[1:]:
        for a, b in zip(results[0], other):
            assert np.array_equal(a, b)


def test_the_thread_count_is_checked():
    tissue, model = _fluid()
    with pytest.raises(vf.ParameterError, match="threads = .* numba has"):
        vf.Simulation(tissue, model, threads=numba.config.NUMBA_NUM_THREADS + 1)
    with pytest.raises(vf.ParameterError, match="threads"):
        vf.Simulation(tissue, model, threads=-1)


#: Tissues of the sweep tests: (make, threshold).  With thresholds this large, flips make
#: edges short that were not (which a sweep with decisions then visits besides its short
#: list) and, in both tissues, two at once (after which it visits every later entry); in
#: the scrambled 600-cell tissue a sweep makes about 80 flips, whose edges lie anywhere in
#: the arrays.
SWEEP_TISSUES = {"voronoi": (lambda: vf.voronoi(150, seed=6), 0.15),
                 "scrambled": (lambda: ref.scrambled(vf.voronoi(600, seed=6)), 0.3)}


@pytest.mark.parametrize("sweep", ["t1_sweep", "t1_sweep_in_place"])
@pytest.mark.parametrize("mesh", SWEEP_TISSUES)
@pytest.mark.parametrize("rule", ["lengthening", "energy"])
def test_a_sweep_with_trials_decided_beforehand_makes_the_same_flips(rule, mesh, sweep):
    """With decisions, a sweep visits the short entries and the edges its flips make short,
    and uses every decision no flip has made stale: the flips, mesh and geometry of the
    sweep that decides every trial itself, bit for bit (t1_sweep_in_place, the cold
    start's sweep, ignores the decisions)."""
    from vertexflow._kernels import t1
    from vertexflow._kernels.t1 import (KEEP, NO_DECISIONS, NO_SHORT, NOT_CANDIDATE, REJECT,
                                        UNDECIDED, trial_decisions)
    from vertexflow.physics import T1_RULES

    t1_sweep = getattr(t1, sweep)
    model = vf.VertexModel(beta=0.3)
    results = []
    deciders = {"serial": trial_decisions, "threads": parallel.trial_decisions_parallel}
    make, threshold = SWEEP_TISSUES[mesh]
    for precomputed in (False, "serial", "threads", "undecided"):
        tissue = make()
        g = model.geometry(tissue)
        edges = tissue.edges
        eligible = np.zeros(tissue.n_half_edges, np.int8)
        rule_args = (T1_RULES[rule], threshold, threshold + 0.05)
        extra = (NO_DECISIONS, NO_SHORT)
        if precomputed == "undecided":  # every entry listed, none decided: nothing skipped
            extra = (np.full(edges.shape[0], UNDECIDED, np.int8), np.arange(edges.shape[0]))
        elif precomputed:
            decisions = np.empty(edges.shape[0], np.int8)
            short = np.empty(edges.shape[0], np.int64)
            n = deciders[precomputed](tissue.he_cell, tissue.he_next, tissue.he_prev,
                                      tissue.he_twin, edges, eligible, *rule_args, model.vector,
                                      g.edge_vec, g.edge_len, g.edge_inv, g.area, g.perimeter,
                                      g.q_edge, decisions, short)
            assert (decisions == KEEP).sum() > 5 and (decisions == REJECT).sum() > 5
            # the short list: exactly the entries of the edges shorter than the threshold
            is_short = g.edge_len[edges] < rule_args[1]
            np.testing.assert_array_equal(short[:n], np.flatnonzero(is_short))
            assert np.all(decisions[~is_short] == NOT_CANDIDATE)
            extra = (decisions, short[:n])
        log = (np.zeros(1000, np.int64), np.zeros((1000, 4), np.int64), np.zeros((1000, 2)),
               np.zeros(1000, np.int64))
        n, bad = t1_sweep(tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_cell,
                          tissue.he_next, tissue.he_prev, tissue.he_twin, tissue.cell_he, edges,
                          eligible, tissue.box.vector, *rule_args, model.vector,
                          model.shape_code, g.edge_vec,
                          g.edge_len, g.edge_inv, g.area, g.perimeter, g.q_edge, g.q_active,
                          *log, 0, 0, *extra)
        results.append((n, tissue.positions, tissue.halfedge_table(), g.area, g.q_edge,
                        log[1][:n]))
    assert results[0][0] > 5, "too few flips: the test checks little"
    for other in results[1:]:
        for a, b in zip(results[0], other):
            assert np.array_equal(a, b)


def test_threaded_trials_list_and_decide_the_short_edges_of_many_blocks_as_one_thread():
    """``trial_decisions_parallel`` lists the short edges block by block on threads and
    moves the lists to the front: over a mesh of several blocks its list, decisions and
    eligibility memo equal those of the one-thread ``trial_decisions``."""
    from vertexflow._kernels.t1 import NOT_CANDIDATE, trial_decisions
    from vertexflow.physics import T1_RULES

    tissue = vf.voronoi(9000, seed=8)
    edges = tissue.edges
    assert edges.shape[0] > 3 * parallel.SHORT_BLOCK
    model = vf.VertexModel(beta=0.3)
    g = model.geometry(tissue)
    threshold = 0.2
    results = []
    for decide in (trial_decisions, parallel.trial_decisions_parallel):
        decisions = np.empty(edges.shape[0], np.int8)
        short = np.full(edges.shape[0], -7, np.int64)
        eligible = np.zeros(tissue.n_half_edges, np.int8)
        n = decide(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, edges,
                   eligible, T1_RULES["lengthening"], threshold, 1.5 * threshold, model.vector,
                   g.edge_vec, g.edge_len, g.edge_inv, g.area, g.perimeter, g.q_edge,
                   decisions, short)
        results.append((short[:n].copy(), decisions, eligible))
    is_short = g.edge_len[edges] < threshold
    np.testing.assert_array_equal(results[0][0], np.flatnonzero(is_short))
    assert is_short.sum() > 100 and np.all(results[0][1][~is_short] == NOT_CANDIDATE)
    for a, b in zip(*results):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="one entry per entry of edges"):
        trial_decisions(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, edges,
                        eligible, T1_RULES["lengthening"], threshold, 1.5 * threshold,
                        model.vector, g.edge_vec, g.edge_len, g.edge_inv, g.area, g.perimeter,
                        g.q_edge, decisions, short[:-1])


@pytest.mark.parametrize("kernel", [integrate.advance_vectorized, parallel.advance_parallel])
def test_the_steps_that_decide_trials_beforehand_ask_for_ordered_edges(kernel):
    """Their sweeps find the entry of an edge by a binary search in ``edges``: a list out of
    order is an error, not wrong flips."""
    tissue = vf.voronoi(80, seed=6)
    tissue.__dict__["_edges"] = tissue.edges[::-1].copy()  # the cached Tissue.edges
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.45))
    sim._kernel = lambda: kernel
    with pytest.raises(ValueError, match="edges must be ascending"):
        sim.run(1)
